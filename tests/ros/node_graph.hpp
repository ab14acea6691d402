#pragma once
// The camera's side of a loopback graph around demoseg_node, shared by the loopback test and the node
// benchmark: frames of a dataset as export-rosbag writes them, their publishers, and the node's outputs.
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/String.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/transform_broadcaster.h>

#include "demoseg/io/dataset.hpp"
#include "demoseg/ros/rosbag_export.hpp"

namespace demoseg::test {

struct Frame {
  sensor_msgs::CameraInfo info;
  geometry_msgs::TransformStamped tf;
  sensor_msgs::PointCloud2 cloud;
};

// The first `n` frames of a dataset as the node would receive them, read back from export-rosbag's bag
// (written to and removed from `scratch_dir`).
inline std::vector<Frame> bagFrames(const io::Dataset& ds, std::size_t n, const std::string& scratch_dir) {
  const std::string path = scratch_dir + "/frames.bag";
  ros1::RosbagExportOptions o;
  o.frames = n;
  ros1::exportRosbag(ds, path, o);
  std::vector<Frame> frames;
  rosbag::Bag bag(path);
  Frame f;
  for (const auto& m : rosbag::View(bag)) {
    if (const auto t = m.instantiate<tf2_msgs::TFMessage>()) f.tf = t->transforms.at(0);
    if (const auto i = m.instantiate<sensor_msgs::CameraInfo>()) f.info = *i;
    if (const auto c = m.instantiate<sensor_msgs::PointCloud2>()) {
      f.cloud = *c;
      frames.push_back(f);
    }
  }
  std::filesystem::remove(path);
  return frames;
}

/// The frame with its cloud, CameraInfo and transform stamped `t`.
inline Frame restamped(Frame f, const ros::Time& t) {
  f.cloud.header.stamp = f.tf.header.stamp = f.info.header.stamp = t;
  return f;
}

// This process's side of the graph: the camera's publishers and the node's outputs.
class Graph {
 public:
  Graph() {
    cloud_ = nh_.advertise<sensor_msgs::PointCloud2>("camera/depth_registered/points", 50);
    info_ = nh_.advertise<sensor_msgs::CameraInfo>("camera/depth_registered/camera_info", 5, true);
    status_sub_ = nh_.subscribe("demoseg/status", 100, &Graph::onStatus, this);
    labels_sub_ = nh_.subscribe("demoseg/labels", 5, &Graph::onLabels, this);
    progress_sub_ = nh_.subscribe("demoseg/progress", 100, &Graph::onProgress, this);
    spinner_.start();
  }

  bool connected(double timeout_s) {
    const auto end = ros::WallTime::now() + ros::WallDuration(timeout_s);
    while (ros::WallTime::now() < end) {
      if (cloud_.getNumSubscribers() > 0 && info_.getNumSubscribers() > 0 && status_sub_.getNumPublishers() > 0 &&
          labels_sub_.getNumPublishers() > 0 && progress_sub_.getNumPublishers() > 0)
        return true;
      ros::WallDuration(0.05).sleep();
    }
    return false;
  }

  void send(const Frame& f, bool with_tf = true) {
    if (with_tf) tf_.sendTransform(f.tf);
    info_.publish(f.info);
    ros::WallDuration(0.02).sleep();  // tf, CameraInfo and cloud travel on separate connections
    cloud_.publish(f.cloud);
  }

  void sendTf(const geometry_msgs::TransformStamped& t) { tf_.sendTransform(t); }
  /// The cloud alone, at once (the CameraInfo is latched): as fast as the transport takes it.
  void sendCloud(const sensor_msgs::PointCloud2& c) { cloud_.publish(c); }

  struct Stream {
    ros::Time last;      ///< the stamp of the last cloud sent
    double seconds = 0;  ///< wall time the stream took
  };
  /// `n` clouds paced at `hz` as a camera delivers them: frames[first], ..., frames[first + cycle - 1] over
  /// and over, the i-th restamped t0 + i / hz, its transform just before it.
  Stream stream(const std::vector<Frame>& frames, std::size_t first, std::size_t cycle, std::size_t n,
                const ros::Time& t0, double hz) {
    Stream out;
    const auto start = ros::WallTime::now();
    for (std::size_t i = 0; i < n; ++i) {
      const Frame f = restamped(frames.at(first + i % cycle), out.last = t0 + ros::Duration(static_cast<double>(i) / hz));
      sendTf(f.tf);
      send(f, false);
      const ros::WallTime next = start + ros::WallDuration(static_cast<double>(i + 1) / hz);
      if (next > ros::WallTime::now()) (next - ros::WallTime::now()).sleep();
    }
    out.seconds = (ros::WallTime::now() - start).toSec();
    return out;
  }

  /// Waits (up to `timeout_s`) for the status, past the first `after`, of the cloud stamped `stamp`, as the
  /// latest one; null on timeout. The last cloud of a burst or a stream is never stale, so it always comes.
  nlohmann::json statusOf(const ros::Time& stamp, std::size_t after, double timeout_s = 60.0) {
    const auto end = ros::WallTime::now() + ros::WallDuration(timeout_s);
    while (ros::WallTime::now() < end) {
      const auto s = waitStatus(after + 1, 1.0);
      if (!s.empty() && s.back()["stamp"] == stamp.toSec()) return s.back();
    }
    return nullptr;
  }

  /// Waits until `n` status messages arrived in all; returns them (empty on timeout).
  std::vector<nlohmann::json> waitStatus(std::size_t n, double timeout_s = 60.0) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return status_.size() >= n; });
    return status_.size() >= n ? status_ : std::vector<nlohmann::json>{};
  }
  std::size_t statusCount() {
    std::lock_guard<std::mutex> lock(mutex_);
    return status_.size();
  }
  /// The labels cloud of the cloud stamped `stamp` (labels, status and progress travel on separate
  /// connections, so any of them may come first).
  sensor_msgs::PointCloud2ConstPtr labels(const ros::Time& stamp, double timeout_s = 10.0) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return labels_ && labels_->header.stamp == stamp; });
    return labels_ && labels_->header.stamp == stamp ? labels_ : nullptr;
  }
  /// The progress once `received` clouds were counted in it.
  nlohmann::json progress(std::size_t received, double timeout_s = 10.0) {
    std::unique_lock<std::mutex> lock(mutex_);
    auto done = [&] { return progress_.is_object() && progress_["received"].get<std::size_t>() >= received; };
    cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), done);
    return progress_;
  }

 private:
  void onStatus(const std_msgs::String::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    status_.push_back(nlohmann::json::parse(m->data));
    cv_.notify_all();
  }
  void onLabels(const sensor_msgs::PointCloud2::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    labels_ = m;
    cv_.notify_all();
  }
  void onProgress(const std_msgs::String::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    progress_ = nlohmann::json::parse(m->data);
    cv_.notify_all();
  }

  ros::NodeHandle nh_;
  ros::AsyncSpinner spinner_{1};
  ros::Publisher cloud_, info_;
  ros::Subscriber status_sub_, labels_sub_, progress_sub_;
  tf2_ros::TransformBroadcaster tf_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<nlohmann::json> status_;
  sensor_msgs::PointCloud2ConstPtr labels_;
  nlohmann::json progress_;
};

}  // namespace demoseg::test
