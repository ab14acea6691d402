// The hand-off between demoseg_node's spinner thread and its processing thread (src/ros/node_main.cpp).
//
// Header-only and free of ROS and PCL so that the same code runs under ThreadSanitizer with plain structs
// (tests/tsan/tsan_node_mailbox.cpp): roscpp is not instrumented, so the node itself cannot be tested there.
// The pointer types are template parameters because roscpp's ConstPtr is boost::shared_ptr<const M>, the
// test's std::shared_ptr<const M>; either works (default-constructible to empty, copyable, testable as bool,
// member swap(), operator*). The callers pass header.seq and the stamp distance, so nothing here needs to
// know a message's layout.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <type_traits>

namespace demoseg::ros1 {

template <class CloudPtr, class InfoPtr, class OdomPtr>
class NodeMailbox {
 public:
  // Bounds the memory and the linear nearest-stamp search when odometry keeps coming and clouds do not.
  static constexpr std::size_t kOdomCapacity = 200;

  /// Spinner thread: `msg` replaces the waiting cloud, if any. `seq` is msg's header.seq.
  void postCloud(const CloudPtr& msg, std::uint32_t seq) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (next_) ++dropped_;  // a newer cloud makes the waiting one stale
    // Clouds roscpp itself dropped before this callback (its queue holds one) show as gaps in seq. The
    // arithmetic stays in uint32 as header.seq's does; a seq that goes back (a restarted publisher) is
    // not a gap, it only restarts the count.
    if (have_seq_ && seq > last_seq_ + 1) dropped_ += seq - last_seq_ - 1;
    have_seq_ = true;
    last_seq_ = seq;
    next_ = msg;
    cv_.notify_one();
  }

  /// Processing thread: the newest cloud, waiting at most `timeout` for one (empty if none came, so the
  /// caller can check for shutdown). When a cloud is taken, `on_take(dropped)` runs under the lock with
  /// the drop count so far, so the count handed on belongs to exactly this cloud.
  template <class OnTake>
  CloudPtr takeCloud(std::chrono::milliseconds timeout, OnTake&& on_take) {
    CloudPtr cloud;
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return static_cast<bool>(next_); });
    if (!next_) return cloud;
    cloud.swap(next_);
    on_take(dropped_);
    return cloud;
  }

  void setInfo(const InfoPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    info_ = msg;
  }
  InfoPtr info() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return info_;
  }

  void postOdom(const OdomPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    odom_.push_back(msg);
    while (odom_.size() > kOdomCapacity) odom_.pop_front();
  }

  /// The held odometry message with the smallest `distance(message)` (the first of equals); empty if none.
  /// `distance` runs under the lock: it must not call back into the mailbox.
  template <class Distance>
  OdomPtr nearestOdom(Distance&& distance) const {
    std::lock_guard<std::mutex> lock(mutex_);
    OdomPtr best;
    std::decay_t<decltype(distance(*best))> best_d{};
    for (const auto& m : odom_) {
      const auto d = distance(*m);
      if (!best || d < best_d) {
        best = m;
        best_d = d;
      }
    }
    return best;
  }

  std::size_t odomCount() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return odom_.size();
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  CloudPtr next_;
  InfoPtr info_;
  std::deque<OdomPtr> odom_;
  std::size_t dropped_ = 0;
  bool have_seq_ = false;
  std::uint32_t last_seq_ = 0;
};

}  // namespace demoseg::ros1
