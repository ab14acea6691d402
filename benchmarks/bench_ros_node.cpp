// demoseg_node under a Kinect's 30 Hz (issue 10, item 1: "keeps up with 30 Hz input on one core"). A private
// rosmaster on loopback, the node as a child process, and this process as the camera: frames 5-19 of
// data/mockup30 as export-rosbag writes them, three times over, restamped 1/30 s apart and paced at 30 Hz.
// Measured per run: clouds segmented and dropped (the node counts every cloud it did not segment), the node
// process's CPU over the stream (all its threads: roscpp receiving each 4.9 MB cloud, tf, segmentation,
// publishing) and its peak resident memory.
//
// "One core" literally: the node runs under `taskset -c 0` and this process (the camera) on the other cores.
//
// The reference, in the same process and interleaved run by run, is the same node with
// `_keep_frame_buffers:=false` (glibc's default allocator thresholds): the ratio is what keeping the per-cloud
// buffers in the heap saves (src/ros/node_main.cpp says why it matters).
//
//   bench_ros_node [runs]     (default 3; about 6 s a run)
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <vector>

#include <sched.h>

#include "../tests/ros/loopback.hpp"
#include "../tests/ros/node_graph.hpp"
#include "machine.hpp"

namespace fs = std::filesystem;
using namespace demoseg;

namespace {

using bench::median;

struct Run {
  double segmented = 0, dropped = 0, cpu_percent = 0, cpu_ms_per_cloud = 0, peak_rss_mb = 0;
};

// One node from start to stop: frame 0 (the plane) and four more to warm up, then the 45-cloud stream.
Run streamOnce(const std::vector<test::Frame>& frames, test::Graph& graph, bool keep_buffers, double t0,
               const std::string& dir) {
  test::Child node({"taskset", "-c", "0", DEMOSEG_NODE, "__name:=demoseg_node", "_tf_cache_s:=600", "_tf_timeout_s:=0.5",
                    std::string("_keep_frame_buffers:=") + (keep_buffers ? "true" : "false")},
                   dir + "/demoseg_node.log");
  if (!graph.connected(30.0)) throw std::runtime_error("demoseg_node did not connect in 30 s:\n" + node.output());
  std::size_t count = graph.statusCount();
  for (std::size_t k = 0; k < 5; ++k) {
    graph.send(test::restamped(frames[k], ros::Time(t0 + static_cast<double>(k))));
    if (graph.waitStatus(++count, 30.0).empty())
      throw std::runtime_error("demoseg_node gave no status for warm-up frame " + std::to_string(k));
  }
  const auto before = graph.waitStatus(count, 1.0).back();
  const std::size_t n = 45;
  const double cpu0 = node.cpuMs();
  const auto sent = graph.stream(frames, 5, 15, n, ros::Time(t0 + 10.0), 30.0);
  const double stream_s = sent.seconds;
  // The last cloud is never stale: its status closes the run.
  const nlohmann::json end = graph.statusOf(sent.last, count);
  if (end.is_null()) throw std::runtime_error("no status for the last cloud of the stream in 60 s");
  Run r;
  r.cpu_percent = (node.cpuMs() - cpu0) / stream_s / 10.0;
  r.segmented = static_cast<double>(graph.statusCount() - count);
  r.dropped = end["dropped"].get<double>() - before["dropped"].get<double>();
  r.cpu_ms_per_cloud = (node.cpuMs() - cpu0) / std::max(1.0, r.segmented);
  r.peak_rss_mb = static_cast<double>(node.peakRssKb()) / 1024.0;
  if (r.segmented + r.dropped != static_cast<double>(n))
    throw std::runtime_error("clouds unaccounted for: " + std::to_string(r.segmented) + " segmented + " +
                             std::to_string(r.dropped) + " dropped != 45");
  node.stop();
  return r;
}

void print(const char* what, const std::vector<Run>& runs) {
  auto col = [&](double Run::*m) {
    std::vector<double> v;
    for (const auto& r : runs) v.push_back(r.*m);
    return v;
  };
  const auto seg = col(&Run::segmented);
  std::printf("%-34s segmented %2.0f/45 (min %2.0f)  dropped %2.0f  CPU %5.1f %% of one core  %5.1f ms/cloud  peak RSS %4.0f MB\n",
              what, median(seg), *std::min_element(seg.begin(), seg.end()), median(col(&Run::dropped)),
              median(col(&Run::cpu_percent)), median(col(&Run::cpu_ms_per_cloud)), median(col(&Run::peak_rss_mb)));
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 3;
  if (runs < 1) {
    std::fprintf(stderr, "bench_ros_node: runs must be >= 1 (got '%s')\n", argv[1]);
    return 2;
  }
  const std::string rosmaster = DEMOSEG_ROSMASTER;
  if (rosmaster.empty() || !fs::exists(rosmaster)) {
    std::fprintf(stderr, "bench_ros_node: rosmaster not found (apt-get install python3-rosmaster)\n");
    return 3;
  }
  const std::string dir = (fs::temp_directory_path() / ("demoseg-bench-ros-" + std::to_string(::getpid()))).string();
  fs::create_directories(dir);
  // The camera's side off core 0, which the node has to itself.
  cpu_set_t others;
  CPU_ZERO(&others);
  for (unsigned c = 1; c < std::thread::hardware_concurrency(); ++c) CPU_SET(c, &others);
  const bool pinned = std::thread::hardware_concurrency() > 1 && ::sched_setaffinity(0, sizeof others, &others) == 0;
  int rc = 0;
  try {
    test::LoopbackMaster master(rosmaster, dir);
    int ros_argc = 1;
    ros::init(ros_argc, argv, "bench_ros_node", ros::init_options::NoSigintHandler);
    std::printf("bench_ros_node: %s, %u hardware threads; %d runs of 45 clouds at 30 Hz (median of runs); the node on "
                "core 0 alone (taskset), the camera %s\n",
                bench::cpuModel().c_str(), std::thread::hardware_concurrency(), runs,
                pinned ? "on the other cores" : "on any core (could not pin it)");
    const auto ds = io::Dataset::open(std::string(DEMOSEG_SOURCE_DIR) + "/data/mockup30");
    const auto frames = test::bagFrames(ds, 20, dir);
    std::vector<Run> ref, keep;
    {
      test::Graph graph;
      for (int r = 0; r < runs; ++r) {
        const double t0 = 1000.0 + 200.0 * r;  // every node sees stamps later than the last one's
        ref.push_back(streamOnce(frames, graph, false, t0, dir));
        keep.push_back(streamOnce(frames, graph, true, t0 + 100.0, dir));
        std::fprintf(stderr, "run %d/%d: reference %.0f segmented %.0f %%, default %.0f segmented %.0f %%\n", r + 1,
                     runs, ref.back().segmented, ref.back().cpu_percent, keep.back().segmented,
                     keep.back().cpu_percent);
      }
    }
    print("reference (glibc default malloc)", ref);
    print("demoseg_node (frame buffers kept)", keep);
    std::vector<double> ratio;
    for (int r = 0; r < runs; ++r) ratio.push_back(keep[r].cpu_ms_per_cloud / ref[r].cpu_ms_per_cloud);
    std::printf("ratio of node CPU per segmented cloud, default / reference: %.2f (median of runs)\n", median(ratio));
    ros::shutdown();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_ros_node: %s\n", e.what());
    rc = 1;
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  return rc;
}
