// demoseg_node on a loopback ROS graph (issue 10, items 1, 4 and 7): a private rosmaster on 127.0.0.1 and a
// free port, the node as a child process, and this test as the camera (clouds, CameraInfo, tf from the
// rosbag of data/mockup30). Checks the node's planes and labels against the library, stale-frame dropping,
// bad input (unorganized cloud, missing transform, NaN pose) and a master that goes away: each an error log
// and a status, never a crash. Skips (exit 77) when rosmaster is absent.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <filesystem>
#include <iostream>
#include <limits>

#include <nlohmann/json.hpp>
#include <pcl/point_types.h>
#include <ros/ros.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include "demoseg/io/dataset.hpp"
#include "demoseg/segmentation/propagator.hpp"
#include "loopback.hpp"
#include "node_graph.hpp"

namespace fs = std::filesystem;
using namespace demoseg;
using demoseg::test::Frame;
using demoseg::test::Graph;
using demoseg::test::bagFrames;

namespace {

std::unique_ptr<test::LoopbackMaster> g_master;
std::string g_dir;

// The node and this process's graph, shared by the test cases in order (the last one stops the master).
struct World {
  io::Dataset ds = io::Dataset::open(std::string(DEMOSEG_SOURCE_DIR) + "/data/mockup30");
  std::vector<Frame> frames = bagFrames(ds, 20, g_dir);
  test::Child node{{DEMOSEG_NODE, "__name:=demoseg_node", "_tf_timeout_s:=0.5", "_master_check_s:=0.3",
                    // mockup30's frames are 6.6 s apart and the burst sends 15 of them at once
                    "_tf_cache_s:=600"},
                   g_dir + "/demoseg_node.log"};
  Graph graph;
};

World& world() {
  static World w;
  return w;
}

std::size_t labelMismatches(const LabelImage& a, const sensor_msgs::PointCloud2& cloud) {
  sensor_msgs::PointCloud2ConstIterator<std::uint32_t> l(cloud, "label");
  std::size_t bad = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i, ++l) bad += *l != a.data[i];
  return bad;
}

}  // namespace

TEST_CASE("demoseg_node on a loopback master gives the library's planes and labels for mockup30", "[ros][loopback]") {
  auto& w = world();
  REQUIRE(w.graph.connected(30.0));
  auto params = variantParams("odom-refined");
  params.setSeed(42);
  Propagator lib(params);
  const std::size_t n = 5;
  for (std::size_t k = 0; k < n; ++k) {
    const auto f = w.ds.frame<pcl::PointXYZ>(k);
    const auto e = lib.process(*f.cloud, w.ds.camera(), f.odometry, f.timestamp);
    w.graph.send(w.frames[k]);
    const auto status = w.graph.waitStatus(k + 1);
    REQUIRE(status.size() == k + 1);
    const auto& s = status.back();
    INFO("frame " << k << ": " << s.dump());
    REQUIRE(s["status"] != "error");
    CHECK(s["index"] == k);
    Plane p(Eigen::Vector4d(s["plane"][0], s["plane"][1], s["plane"][2], s["plane"][3]));
    CHECK(planeAngle(p, e.plane) * 180.0 / M_PI < 0.1);
    CHECK(std::abs(p.d() - e.plane.d()) < 1e-3);
    // The labels of this frame (published before its status).
    const auto labels = w.graph.labels(w.frames[k].cloud.header.stamp);
    REQUIRE(labels);
    CHECK(labelMismatches(e.labels, *labels) == 0);
  }
  const auto progress = w.graph.progress(n);
  CHECK(progress["received"] == n);
  CHECK(progress["processed"] == n);
  CHECK(progress["dropped"] == 0);
}

TEST_CASE("demoseg_node drops stale clouds instead of queueing them, and counts them", "[ros][loopback]") {
  auto& w = world();
  const std::size_t before = w.graph.statusCount();
  const auto p0 = w.graph.progress(before);
  // 15 clouds back to back, their transforms first: a 4.9 MB cloud takes a few ms to cross loopback, and a
  // frame about 15 ms to segment, so the node must drop some.
  const std::size_t burst = 15;
  const double cpu0 = w.node.cpuMs();
  for (std::size_t k = 5; k < 5 + burst; ++k) w.graph.sendTf(w.frames[k].tf);
  ros::WallDuration(0.05).sleep();  // tf and clouds travel on separate connections
  for (std::size_t k = 5; k < 5 + burst; ++k) w.graph.sendCloud(w.frames[k].cloud);
  // The last cloud is always processed: it is never stale.
  const nlohmann::json last = w.graph.statusOf(w.frames[4 + burst].cloud.header.stamp, before);
  REQUIRE(!last.is_null());
  // The last cloud is the last one taken: the progress after it has every count of the burst.
  const std::size_t statuses = w.graph.statusCount() - before;
  const auto p = w.graph.progress(p0["received"].get<std::size_t>() + statuses);
  REQUIRE(p["received"].get<std::size_t>() == p0["received"].get<std::size_t>() + statuses);
  const std::size_t processed = p["processed"].get<std::size_t>() - p0["processed"].get<std::size_t>();
  const std::size_t dropped = p["dropped"].get<std::size_t>() - p0["dropped"].get<std::size_t>();
  INFO("burst of " << burst << ": " << processed << " processed, " << dropped << " dropped");
  const double cpu = w.node.cpuMs() - cpu0;
  // A figure for docs/ros.md, not asserted: the node process's CPU (all its threads: roscpp receiving all 15
  // clouds, tf, segmenting the ones it kept, publishing) per segmented cloud.
  std::cout << "loopback: burst of " << burst << " clouds: " << processed << " processed, " << dropped
            << " dropped; demoseg_node CPU " << cpu << " ms in all, " << (processed ? cpu / processed : 0.0)
            << " ms per processed cloud\n";
  // Every cloud is accounted for: segmented or dropped as stale, none queued up, none lost silently.
  CHECK(processed + dropped == burst);
  CHECK(dropped > 0);  // dropped, not queued: a queue would have segmented all 15
  CHECK(statuses == processed);
  CHECK(p["rejected"] == p0["rejected"]);
  CHECK(last["dropped"] == p["dropped"]);
}

TEST_CASE("demoseg_node under a 30 Hz stream: every cloud segmented or dropped, and what it costs", "[ros][loopback]") {
  auto& w = world();
  const std::size_t before = w.graph.statusCount();
  const auto p0 = w.graph.progress(before);
  // Frames 5-19 three times over (the refined variant registers every frame to frame 0, so the order does
  // not matter), restamped 1/30 s apart after the last one sent, and paced at 30 Hz as a Kinect delivers them.
  const std::size_t n = 45;
  const double cpu0 = w.node.cpuMs();
  const auto sent = w.graph.stream(w.frames, 5, 15, n, w.frames[19].cloud.header.stamp + ros::Duration(10.0), 30.0);
  const double stream_s = sent.seconds;
  const nlohmann::json last = w.graph.statusOf(sent.last, before);
  REQUIRE(!last.is_null());
  const double cpu = w.node.cpuMs() - cpu0;
  const std::size_t statuses = w.graph.statusCount() - before;
  const auto p = w.graph.progress(p0["received"].get<std::size_t>() + statuses);
  const std::size_t processed = p["processed"].get<std::size_t>() - p0["processed"].get<std::size_t>();
  const std::size_t dropped = p["dropped"].get<std::size_t>() - p0["dropped"].get<std::size_t>();
  std::cout << "loopback: " << n << " clouds at 30 Hz (" << stream_s << " s): " << processed << " segmented, " << dropped
            << " dropped; demoseg_node CPU " << cpu << " ms (" << cpu / stream_s / 10.0 << " % of one core), "
            << (processed ? cpu / processed : 0.0) << " ms per segmented cloud\n";
  CHECK(processed + dropped == n);
  CHECK(p["rejected"] == p0["rejected"]);
}

TEST_CASE("demoseg_node rejects bad clouds and poses with an error log and a status, and keeps running",
          "[ros][loopback]") {
  auto& w = world();
  auto base = w.frames[19];
  std::size_t count = w.graph.statusCount();
  auto expectError = [&](const std::string& what) {
    const auto s = w.graph.waitStatus(++count, 30.0);
    REQUIRE(s.size() == count);
    INFO(s.back().dump());
    CHECK(s.back()["status"] == "error");
    CHECK_THAT(s.back()["message"].get<std::string>(), Catch::Contains(what));
    CHECK(w.node.running());
  };
  SECTION("all three in turn") {
    // A cloud that is not organized: the same points as one row.
    auto flat = base;
    flat.cloud.header.stamp += ros::Duration(0.5);
    flat.tf.header.stamp = flat.cloud.header.stamp;
    flat.cloud.width *= flat.cloud.height;
    flat.cloud.height = 1;
    flat.cloud.row_step = flat.cloud.point_step * flat.cloud.width;
    w.graph.send(flat);
    expectError("not organized");

    // A cloud whose frame has no transform from odom.
    auto lost = base;
    lost.cloud.header.stamp += ros::Duration(1.0);
    lost.cloud.header.frame_id = "nowhere_optical_frame";
    w.graph.send(lost, false);
    expectError("no transform odom -> nowhere_optical_frame");

    // A NaN pose on tf: tf2 refuses it, so the cloud has no transform either.
    auto nan = base;
    nan.cloud.header.stamp += ros::Duration(1.5);
    nan.cloud.header.frame_id = "nan_optical_frame";
    nan.tf.child_frame_id = "nan_optical_frame";
    nan.tf.header.stamp = nan.cloud.header.stamp;
    nan.tf.transform.translation.x = std::numeric_limits<double>::quiet_NaN();
    w.graph.send(nan);
    expectError("no transform odom -> nan_optical_frame");
  }
  ros::WallDuration(0.3).sleep();
  const auto log = w.node.output();
  CHECK_THAT(log, Catch::Contains("[ERROR]") && Catch::Contains("rejected: the cloud is not organized"));
  CHECK_THAT(log, Catch::Contains("rejected: no transform odom -> nowhere_optical_frame"));
}

TEST_CASE("demoseg_node outlives its master: an error log, and connected topics keep flowing", "[ros][loopback]") {
  auto& w = world();
  g_master->stop();
  ros::WallDuration(1.5).sleep();
  CHECK(w.node.running());
  CHECK_THAT(w.node.output(), Catch::Contains("does not answer"));
  // Publisher-subscriber connections are peer to peer: a good cloud still gets its status.
  const std::size_t count = w.graph.statusCount();
  auto f = w.frames[19];
  f.cloud.header.stamp += ros::Duration(2.0);
  f.tf.header.stamp = f.cloud.header.stamp;
  w.graph.send(f);
  const auto s = w.graph.waitStatus(count + 1, 30.0);
  REQUIRE(s.size() == count + 1);
  CHECK(s.back()["status"] != "error");
  CHECK(w.node.running());
}

int main(int argc, char** argv) {
  const std::string rosmaster = DEMOSEG_ROSMASTER;
  if (rosmaster.empty() || !fs::exists(rosmaster)) {
    std::cout << "SKIPPED: rosmaster not found (apt-get install python3-rosmaster); the loopback ROS tests need it\n";
    return 77;
  }
  g_dir = (fs::temp_directory_path() / ("demoseg-ros-loopback-" + std::to_string(::getpid()))).string();
  fs::create_directories(g_dir);
  int rc = 1;
  {
    g_master = std::make_unique<test::LoopbackMaster>(rosmaster, g_dir);
    std::cout << "loopback: rosmaster at " << g_master->uri() << ", logs in " << g_dir << "\n";
    int ros_argc = 1;
    ros::init(ros_argc, argv, "demoseg_loopback_test", ros::init_options::NoSigintHandler);
    rc = Catch::Session().run(argc, argv);
    if (rc != 0) std::cout << "demoseg_node's log:\n" << world().node.output() << "\n";
    world().node.stop();
    ros::shutdown();
    g_master.reset();
  }
  std::error_code ec;
  if (rc == 0) fs::remove_all(g_dir, ec);
  return rc;
}
