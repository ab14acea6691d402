// ThreadSanitizer driver for demoseg_node's thread hand-off (include/demoseg/ros/mailbox.hpp; docs/reliability.md,
// "Sanitizers"). The node itself cannot run here (roscpp is not instrumented, and its spinner thread is
// roscpp's), so this drives the same NodeMailbox the node uses with plain structs in std::shared_ptr<const>:
// producer threads play roscpp's spinner (clouds at a high rate with deliberate seq gaps, CameraInfo,
// odometry) while a consumer plays run() and handle() (the timed wait, the drop count under the lock, info(),
// the nearest-stamp odometry search). A race is TSan's report and exit code 66. The accounting is checked
// exactly, at every take and at the end, and the lookups against what was posted, so wrong behaviour fails too.
// `tsan_node_mailbox [SCENARIO]` runs one scenario; without one, all of them.
//
// Measured with the options of tests/tsan/CMakeLists.txt, each lock of the mailbox removed in turn: postCloud()'s
// reported in 20 of 20 runs, postOdom()'s in 20 of 20, info()'s in 19 of 20 (every other call takes the same
// mutex, and its happens-before edges hide a race that does not fall between two of them). Wrong counting, a
// cap of 201, the newer of two equally near odometry messages and a missing notify each fail a CHECK.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "tsan_check.hpp"
#include "demoseg/ros/mailbox.hpp"

using tsan_check::Clock;
using std::chrono::milliseconds;

namespace {

struct Cloud {
  std::uint32_t seq = 0;
  double stamp = 0;
};
struct Info {
  int id = 0;
};
struct Odom {
  double stamp = 0;
  int id = 0;
};
using CloudPtr = std::shared_ptr<const Cloud>;
using InfoPtr = std::shared_ptr<const Info>;
using OdomPtr = std::shared_ptr<const Odom>;
using Mailbox = demoseg::ros1::NodeMailbox<CloudPtr, InfoPtr, OdomPtr>;
constexpr std::size_t kCap = Mailbox::kOdomCapacity;

using tsan_check::g_failures;
using tsan_check::g_scenario;
using tsan_check::since;

CloudPtr cloud(std::uint32_t seq) { return std::make_shared<const Cloud>(Cloud{seq, static_cast<double>(seq)}); }

// Takes without waiting long; the drop count handed to on_take, or -1 if nothing was taken.
long long takeNow(Mailbox& mb, CloudPtr& out) {
  long long dropped = -1;
  out = mb.takeCloud(milliseconds(1), [&](std::size_t d) { dropped = static_cast<long long>(d); });
  return dropped;
}

// ---- scenarios ----------------------------------------------------------------------------------------

// The node's rules one call at a time (a race needs threads; these are the values the threaded runs rely on).
void seqRules() {
  Mailbox mb;
  CloudPtr c;
  CHECK(takeNow(mb, c) == -1 && !c, "an empty mailbox gave a cloud");
  mb.postCloud(cloud(5), 5);
  CHECK(takeNow(mb, c) == 0 && c && c->seq == 5, "first cloud");
  CHECK(takeNow(mb, c) == -1 && !c, "a cloud was taken twice");
  mb.postCloud(cloud(6), 6);
  CHECK(takeNow(mb, c) == 0 && c && c->seq == 6, "next seq: no drop");
  mb.postCloud(cloud(9), 9);
  CHECK(takeNow(mb, c) == 2 && c && c->seq == 9, "a gap of 2 (7, 8)");
  mb.postCloud(cloud(10), 10);
  mb.postCloud(cloud(11), 11);
  CHECK(takeNow(mb, c) == 3 && c && c->seq == 11, "10 replaced by 11: newest wins, one more dropped");
  mb.postCloud(cloud(12), 12);
  mb.postCloud(cloud(3), 3);  // a restarted publisher: not a gap, but 12 was still replaced
  CHECK(takeNow(mb, c) == 4 && c && c->seq == 3, "seq back to 3");
  mb.postCloud(cloud(4), 4);
  CHECK(takeNow(mb, c) == 4 && c && c->seq == 4, "after the restart, 4 follows 3");
  // uint32 arithmetic as header.seq's: a jump forward counts its whole gap (the count is a size_t), and
  // 0xffffffff + 1 is 0, so the wrap is no gap.
  const long long jump = 4 + (0xfffffffdLL - 4 - 1);
  mb.postCloud(cloud(0xfffffffdu), 0xfffffffdu);
  const long long at_jump = takeNow(mb, c);
  mb.postCloud(cloud(0xffffffffu), 0xffffffffu);
  const long long before_wrap = takeNow(mb, c);
  mb.postCloud(cloud(0), 0);
  const long long at_wrap = takeNow(mb, c);
  mb.postCloud(cloud(2), 2);
  const long long after_wrap = takeNow(mb, c);
  CHECK(at_jump == jump && before_wrap == jump + 1 && at_wrap == jump + 1 && after_wrap == jump + 2,
        "around the wrap: %lld, %lld, %lld, %lld (expected %lld, +1, +1, +2)", at_jump, before_wrap, at_wrap,
        after_wrap, jump);
}

// Nearest-stamp search: evicted messages are never returned, ties go to the older, empty gives none.
void nearestOdom() {
  Mailbox mb;
  auto at = [](double t) { return [t](const Odom& m) { return std::abs(m.stamp - t); }; };
  CHECK(!mb.nearestOdom(at(0)), "no odometry yet, but a message was returned");
  CHECK(!mb.info(), "no info yet, but one was returned");
  const int n = 300;
  for (int k = 0; k < n; ++k) {
    mb.postOdom(std::make_shared<const Odom>(Odom{10.0 * k, k}));
    CHECK(mb.odomCount() == std::min<std::size_t>(k + 1, kCap), "%zu held after %d", mb.odomCount(), k + 1);
  }
  const int oldest = n - static_cast<int>(kCap);  // 100: ids 0..99 were evicted
  struct Case {
    double t;
    int id;
  };
  const Case cases[] = {{-5.0, oldest},          {0.0, oldest},           {10.0 * oldest - 4.9, oldest},
                        {10.0 * 150, 150},       {10.0 * 150 + 4.9, 150}, {10.0 * 150 + 5.0, 150},  // a tie: the older
                        {10.0 * 150 + 5.1, 151}, {10.0 * (n - 1), n - 1}, {1e9, n - 1}};
  for (const auto& cs : cases) {
    const OdomPtr m = mb.nearestOdom(at(cs.t));
    CHECK(m && m->id == cs.id, "nearest to %.1f: id %d, expected %d", cs.t, m ? m->id : -1, cs.id);
  }
  mb.setInfo(std::make_shared<const Info>(Info{7}));
  mb.setInfo(std::make_shared<const Info>(Info{8}));
  CHECK(mb.info() && mb.info()->id == 8, "the latest info is not the one returned");
}

// The node's threads at full speed: one cloud producer with seq gaps, one info and one odometry producer,
// and the consumer taking clouds and looking up odometry, slowed down every `slow_every` takes (0: never).
void stream(int slow_every) {
  constexpr std::uint32_t kFirst = 1000;
  constexpr int kClouds = 100000;
  constexpr int kInfos = 3000;
  constexpr int kOdoms = 20000;
  Mailbox mb;
  std::atomic<bool> odom_started{false};
  std::uint32_t last_seq = 0;
  std::uint32_t gaps = 0;

  std::thread cloud_producer([&] {
    std::uint32_t seq = kFirst;
    for (int i = 0; i < kClouds; ++i) {
      if (i % 97 == 96) {  // a deliberate gap: as if roscpp had dropped 1-3 clouds before the callback
        const std::uint32_t skip = 1 + static_cast<std::uint32_t>(i % 3);
        seq += skip;
        gaps += skip;
      }
      mb.postCloud(cloud(seq), seq);
      last_seq = seq;
      ++seq;
    }
  });
  int last_info = 0;
  std::atomic<bool> producer_done{false};
  std::thread info_producer([&] {  // for as long as clouds come, so that the consumer's info() meets it
    int k = 0;
    do mb.setInfo(std::make_shared<const Info>(Info{++k}));
    while (k < kInfos || !producer_done);
    last_info = k;
  });
  std::thread odom_producer([&] {
    for (int k = 0; k < kOdoms; ++k) {
      mb.postOdom(std::make_shared<const Odom>(Odom{static_cast<double>(k), k}));
      odom_started = true;
      const std::size_t held = mb.odomCount();
      CHECK(held >= 1 && held <= kCap, "%zu odometry messages held", held);
    }
  });

  // The consumer ends when it has taken the last seq: the last cloud posted is never replaced.
  std::size_t taken = 0, dropped = 0, max_held = 0, lookups = 0;
  std::uint32_t prev_seq = 0;
  int prev_info = 0;
  bool done = false;
  std::thread consumer([&] {
    std::size_t empty_after_done = 0;
    while (!done) {
      std::size_t d = 0;
      bool called = false;
      const CloudPtr c = mb.takeCloud(milliseconds(100), [&](std::size_t n) {
        d = n;
        called = true;
      });
      if (!c) {
        CHECK(!called, "on_take ran without a cloud");
        // Clouds come faster than the timeout: an empty wait means the producer is done (and, unless a cloud
        // was lost, its last cloud was taken already).
        if (producer_done) {
          done = prev_seq == last_seq;
          if (!done && ++empty_after_done > 2) break;
        }
        continue;
      }
      CHECK(called, "a cloud without its drop count");
      ++taken;
      CHECK(taken == 1 || c->seq > prev_seq, "seq %u after %u", c->seq, prev_seq);
      CHECK(d >= dropped, "the drop count went back from %zu to %zu", dropped, d);
      // Under the lock, every seq up to the one taken is taken or dropped, and none after it is posted yet.
      CHECK(taken + d == static_cast<std::size_t>(c->seq - kFirst) + 1, "seq %u: %zu taken + %zu dropped != %u", c->seq,
            taken, d, c->seq - kFirst + 1);
      dropped = d;
      prev_seq = c->seq;
      if (const InfoPtr info = mb.info()) {
        CHECK(info->id >= prev_info, "info %d after %d", info->id, prev_info);
        prev_info = info->id;
      }
      if (odom_started) {
        // Odometry stamps are the ids 0, 1, 2 ...: the held ones are a run [lo, hi] of at most kCap, and the
        // nearest to q + 0.3 is q clamped to it. lo and hi are seen inside the search, i.e. under its lock.
        const double q = static_cast<double>(c->seq % static_cast<std::uint32_t>(kOdoms)) + 0.3;
        int lo = kOdoms, hi = -1;
        std::size_t held = 0;
        const OdomPtr m = mb.nearestOdom([&](const Odom& o) {
          lo = std::min(lo, o.id);
          hi = std::max(hi, o.id);
          ++held;
          return std::abs(o.stamp - q);
        });
        const int want = std::clamp(static_cast<int>(q), lo, hi);
        CHECK(m && m->id == want, "nearest to %.1f among [%d, %d]: %d", q, lo, hi, m ? m->id : -1);
        CHECK(held >= 1 && held <= kCap && static_cast<int>(held) == hi - lo + 1, "%zu held as [%d, %d]", held, lo, hi);
        max_held = std::max(max_held, held);
        ++lookups;
      }
      if (slow_every && taken % slow_every == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
      if (producer_done && c->seq == last_seq) done = true;
    }
  });

  cloud_producer.join();
  producer_done = true;
  info_producer.join();
  odom_producer.join();
  consumer.join();
  const std::size_t span = static_cast<std::size_t>(last_seq - kFirst) + 1;
  CHECK(done && prev_seq == last_seq, "the consumer's last cloud is %u, the last posted %u", prev_seq, last_seq);
  CHECK(taken + dropped == span, "%zu taken + %zu dropped != %zu seq numbers", taken, dropped, span);
  CHECK(span == kClouds + gaps && dropped >= gaps, "%zu seq numbers, %d posted, %u skipped", span, kClouds, gaps);
  CHECK(mb.info() && mb.info()->id == last_info, "the final info is %d of %d", mb.info() ? mb.info()->id : -1,
        last_info);
  CHECK(mb.odomCount() == kCap, "%zu odometry messages held at the end", mb.odomCount());
  const OdomPtr last = mb.nearestOdom([](const Odom& o) { return std::abs(o.stamp - 1e9); });
  CHECK(last && last->id == kOdoms - 1, "the newest odometry is %d", last ? last->id : -1);
  CHECK(dropped > gaps, "no cloud was replaced: %zu dropped, %u in gaps", dropped, gaps);
  std::printf("%s: %zu taken, %zu dropped (%u in gaps), %zu lookups, at most %zu odometry held\n", g_scenario, taken,
              dropped, gaps, lookups, max_held);
}

// The waits of run(): an empty wait returns after its timeout, a post wakes a waiter well before it, and a
// consumer told to stop (ros::ok() false in the node) leaves within one timeout.
void waitAndShutdown() {
  Mailbox mb;
  auto t0 = Clock::now();
  bool called = false;
  CloudPtr c = mb.takeCloud(milliseconds(100), [&](std::size_t) { called = true; });
  const double empty_s = since(t0);
  CHECK(!c && !called && empty_s >= 0.095 && empty_s < 1.0, "an empty wait took %.3f s", empty_s);

  // Woken by the post, not by the (long) timeout: the notify is there.
  std::atomic<double> woke_s{-1};
  std::thread waiter([&] {
    const auto w0 = Clock::now();
    const CloudPtr got = mb.takeCloud(milliseconds(20000), [](std::size_t) {});
    CHECK(got && got->seq == 1, "the waiter got %d", got ? static_cast<int>(got->seq) : -1);
    woke_s = since(w0);
  });
  std::this_thread::sleep_for(milliseconds(50));
  mb.postCloud(cloud(1), 1);
  waiter.join();
  CHECK(woke_s >= 0.0 && woke_s < 2.0, "the waiter woke after %.3f s", woke_s.load());

  // run()'s loop with a stop flag for ros::ok(), fed for a while and then idle.
  std::atomic<bool> ok{true};
  std::atomic<std::uint32_t> last_taken{0};
  std::atomic<int> empty_waits{0};
  std::thread consumer([&] {
    while (ok) {
      const CloudPtr got = mb.takeCloud(milliseconds(100), [](std::size_t) {});
      if (!got) {
        ++empty_waits;
        continue;
      }
      last_taken = got->seq;
    }
  });
  for (std::uint32_t s = 2; s <= 50; ++s) {
    mb.postCloud(cloud(s), s);
    std::this_thread::sleep_for(milliseconds(2));
  }
  std::this_thread::sleep_for(milliseconds(250));  // idle: the consumer is in its timed waits
  const auto stop0 = Clock::now();
  ok = false;
  consumer.join();
  const double stop_s = since(stop0);
  CHECK(stop_s < 0.5, "the consumer took %.3f s to stop (timeout 0.1 s)", stop_s);
  CHECK(last_taken == 50, "the last cloud taken before the stop is %u", last_taken.load());
  CHECK(empty_waits >= 1, "%d empty waits in 0.25 s idle: the waits did not time out", empty_waits.load());
  CloudPtr left;
  CHECK(takeNow(mb, left) == -1, "a cloud was left in the mailbox");
  std::printf("%s: empty wait %.3f s, woken in %.3f s, stopped in %.3f s\n", g_scenario, empty_s, woke_s.load(),
              stop_s);
}

struct Scenario {
  const char* name;
  void (*run)();
};
const Scenario kScenarios[] = {{"seq-rules", seqRules},
                               {"nearest-odom", nearestOdom},
                               {"stream-fast-consumer", [] { stream(0); }},
                               {"stream-slow-consumer", [] { stream(16); }},
                               {"wait-and-shutdown", waitAndShutdown}};

int runScenario(const Scenario& sc) {
  g_scenario = sc.name;
  g_failures = 0;
  const auto t0 = Clock::now();
  try {
    sc.run();
  } catch (const std::exception& e) {
    CHECK(false, "exception: %s", e.what());
  }
  if (g_failures)
    std::printf("%s: FAILED (%d checks), %.2f s\n", sc.name, g_failures, since(t0));
  else
    std::printf("%s: ok, %.2f s\n", sc.name, since(t0));
  return g_failures ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  if (argc > 2) {
    std::fprintf(stderr, "usage: tsan_node_mailbox [SCENARIO]\n");
    return 2;
  }
  int rc = 0, ran = 0;
  for (const auto& sc : kScenarios) {
    if (argc == 2 && std::strcmp(argv[1], sc.name) != 0) continue;
    ++ran;
    if (runScenario(sc)) rc = 1;
  }
  if (ran == 0) {
    std::fprintf(stderr, "tsan_node_mailbox: no scenario '%s'\n", argv[1]);
    return 2;
  }
  std::printf("tsan_node_mailbox: %s\n", rc ? "FAILED" : "all scenarios passed");
  return rc;
}
