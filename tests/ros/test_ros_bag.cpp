// demoseg::ros without a master: the rosbag of data/mockup30 (demoseg export-rosbag's code) played through
// the very processor demoseg_node runs, against the library run on the folder; and the bad inputs the node
// must reject (item 4 and 7 of issue 10).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <iostream>
#include <filesystem>
#include <limits>

#include <nlohmann/json.hpp>
#include <pcl/point_types.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2/buffer_core.h>
#include <tf2_msgs/TFMessage.h>

#include "demoseg/core/error.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/ros/depth_cloud.hpp"
#include "demoseg/ros/frame_processor.hpp"
#include "demoseg/ros/rosbag_export.hpp"
#include "demoseg/segmentation/propagator.hpp"

namespace fs = std::filesystem;
using namespace demoseg;

namespace {

double threadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

const std::string kMockup = std::string(DEMOSEG_SOURCE_DIR) + "/data/mockup30";

struct TempFile {
  fs::path path;
  explicit TempFile(const std::string& name)
      : path(fs::temp_directory_path() / ("demoseg-ros-" + std::to_string(::getpid()) + "-" + name)) {}
  ~TempFile() {
    std::error_code ec;
    fs::remove(path, ec);
  }
};

PropagatorParams toolParams() {
  auto p = variantParams("odom-refined");
  p.setSeed(42);  // demoseg segment's default seed, and the node's
  return p;
}

std::size_t labelMismatches(const LabelImage& a, const sensor_msgs::PointCloud2& cloud) {
  sensor_msgs::PointCloud2ConstIterator<std::uint32_t> l(cloud, "label");
  std::size_t bad = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i, ++l) bad += *l != a.data[i];
  return bad;
}

sensor_msgs::PointCloud2 organizedCloud(int w, int h, float z) {
  sensor_msgs::PointCloud2 m;
  sensor_msgs::PointCloud2Modifier mod(m);
  mod.setPointCloud2FieldsByString(1, "xyz");
  mod.resize(static_cast<std::size_t>(w) * h);
  m.width = static_cast<std::uint32_t>(w);
  m.height = static_cast<std::uint32_t>(h);
  m.row_step = m.point_step * m.width;
  sensor_msgs::PointCloud2Iterator<float> x(m, "x"), y(m, "y"), zz(m, "z");
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u, ++x, ++y, ++zz) {
      *x = (u - w / 2) * z / 580.f;
      *y = (v - h / 2) * z / 580.f;
      *zz = z;
    }
  m.header.frame_id = "cam";
  m.header.stamp = ::ros::Time(5.0);
  return m;
}

}  // namespace

TEST_CASE("a rosbag of mockup30 through the node's processor gives the library's planes and labels", "[ros]") {
  const auto ds = io::Dataset::open(kMockup);
  TempFile bag_file("mockup30.bag");
  const auto exported = ros1::exportRosbag(ds, bag_file.path.string());
  REQUIRE(exported.frames == ds.size());

  // The library on the folder, as `demoseg segment data/mockup30` runs it.
  Propagator lib(toolParams());
  std::vector<FrameResult> expected;
  std::vector<double> lib_ms, node_ms;  // thread CPU time a frame, for the report line below (not asserted)
  for (std::size_t k = 0; k < ds.size(); ++k) {
    const auto f = ds.frame<pcl::PointXYZ>(k);
    const double t0 = threadCpuMs();
    expected.push_back(lib.process(*f.cloud, ds.camera(), f.odometry, f.timestamp));
    lib_ms.push_back(threadCpuMs() - t0);
  }

  // The bag, message by message, as the node receives it: tf into a buffer, CameraInfo, then the cloud.
  ros1::FrameProcessor node(toolParams());
  tf2::BufferCore tf(::ros::Duration(3600.0));
  std::optional<CameraIntrinsics> camera;
  rosbag::Bag bag(bag_file.path.string());
  rosbag::View view(bag);
  std::size_t k = 0, clouds = 0;
  for (const auto& m : view) {
    if (const auto t = m.instantiate<tf2_msgs::TFMessage>()) {
      for (const auto& ts : t->transforms) REQUIRE(tf.setTransform(ts, "bag"));
    } else if (const auto info = m.instantiate<sensor_msgs::CameraInfo>()) {
      camera = ros1::cameraFromInfo(*info);
    } else if (const auto cloud = m.instantiate<sensor_msgs::PointCloud2>()) {
      ++clouds;
      REQUIRE(camera);
      REQUIRE(cloud->height == 480);
      const auto odom = ros1::lookupOdometry(tf, "odom", cloud->header.frame_id, cloud->header.stamp);
      REQUIRE(odom.pose);
      // The pose survives tf (double precision end to end) to rounding.
      CHECK((odom.pose->matrix() - ds.odometry(k).matrix()).cwiseAbs().maxCoeff() < 1e-12);
      const double t0 = threadCpuMs();
      const auto out = node.process(*cloud, *camera, odom);
      node_ms.push_back(threadCpuMs() - t0);
      REQUIRE(out.ok);
      const auto& e = expected[k];
      INFO("frame " << k);
      CHECK(out.result.status == e.status);
      // The tolerance: the same planes within 0.1 deg and 1 mm ...
      CHECK(planeAngle(out.result.plane, e.plane) * 180.0 / M_PI < 0.1);
      CHECK(std::abs(out.result.plane.d() - e.plane.d()) < 1e-3);
      // ... and the same labels, pixel for pixel, in the published cloud.
      CHECK(labelMismatches(e.labels, out.labels) == 0);
      CHECK(out.result.obstacles.size() == e.obstacles.size());
      const auto status = nlohmann::json::parse(out.status_json);
      CHECK(status["index"] == k);
      CHECK(status["status"] == toString(e.status));
      CHECK(std::abs(status["plane"][3].get<double>() - e.plane.d()) < 1e-9);
      CHECK(status["dropped"] == 0);
      ++k;
    }
  }
  // Frame 0 (RANSAC) is not what a 30 Hz stream pays: the median is.
  std::cout << "ros: mockup30 thread CPU a frame (median of " << ds.size() << "): library " << median(lib_ms)
            << " ms, node processor (PointCloud2 -> PCL, propagator, labels cloud, markers, JSON, laser designation) " << median(node_ms)
            << " ms\n";
  CHECK(clouds == ds.size());
  CHECK(node.stats().processed == ds.size());
  CHECK(node.stats().rejected == 0);
}

TEST_CASE("export-rosbag writes a cloud, its CameraInfo and the odometry tf per frame", "[ros]") {
  const auto ds = io::Dataset::open(kMockup);
  TempFile bag_file("three.bag");
  ros1::RosbagExportOptions o;
  o.first = 2;
  o.frames = 3;
  o.rgb = false;
  o.compression = "none";
  REQUIRE(ros1::exportRosbag(ds, bag_file.path.string(), o).frames == 3);
  rosbag::Bag bag(bag_file.path.string());
  rosbag::View view(bag);
  std::size_t clouds = 0, tfs = 0, infos = 0;
  for (const auto& m : view) {
    if (m.getTopic() == o.cloud_topic) {
      const auto c = m.instantiate<sensor_msgs::PointCloud2>();
      REQUIRE(c);
      CHECK(c->point_step == 12);  // x, y, z float32, no padding
      CHECK(c->header.frame_id == o.camera_frame);
      CHECK(c->header.stamp.toSec() == Approx(ds.timestamp(2 + clouds)).margin(1e-9));
      // The first valid pixel equals the dataset's back-projection.
      const auto f = ds.frame<pcl::PointXYZ>(2 + clouds);
      sensor_msgs::PointCloud2ConstIterator<float> z(*c, "z");
      std::size_t i = 0;
      while (!std::isfinite((*f.cloud)[i].z)) ++i, ++z;
      CHECK(*z == (*f.cloud)[i].z);
      ++clouds;
    } else if (m.getTopic() == "/tf") {
      ++tfs;
    } else if (m.getTopic() == o.camera_info_topic) {
      const auto info = m.instantiate<sensor_msgs::CameraInfo>();
      CHECK(info->K[0] == ds.camera().fx);
      CHECK(info->K[5] == ds.camera().cy);
      ++infos;
    }
  }
  CHECK(clouds == 3);
  CHECK(tfs == 3);
  CHECK(infos == 3);
}

TEST_CASE("export-rosbag refuses bad options and an unwritable path", "[ros]") {
  const auto ds = io::Dataset::open(kMockup);
  ros1::RosbagExportOptions o;
  o.compression = "zip";
  CHECK_THROWS_AS(ros1::exportRosbag(ds, "/tmp/x.bag", o), ParameterError);
  o = {};
  o.first = 99;
  CHECK_THROWS_AS(ros1::exportRosbag(ds, "/tmp/x.bag", o), ParameterError);
  CHECK_THROWS_AS(ros1::exportRosbag(ds, "/nonexistent/dir/x.bag"), OutputError);
}

TEST_CASE("bad input to the node's processor is an error status, never a crash", "[ros]") {
  ros1::FrameProcessor node(toolParams());
  CameraIntrinsics cam;  // 640x480, fx 580
  ros1::OdometryLookup good;
  good.pose = Pose::Identity();

  SECTION("an unorganized cloud") {
    auto c = organizedCloud(640 * 480, 1, 1.5f);
    const auto out = node.process(c, cam, good);
    CHECK_FALSE(out.ok);
    CHECK_THAT(out.error, Catch::Contains("not organized"));
    const auto j = nlohmann::json::parse(out.status_json);
    CHECK(j["status"] == "error");
    CHECK(j["frame_id"] == "cam");
  }
  SECTION("a cloud of another size than the camera") {
    const auto out = node.process(organizedCloud(320, 240, 1.5f), cam, good);
    CHECK_FALSE(out.ok);
    CHECK_THAT(out.error, Catch::Contains("320x240, the camera 640x480"));
  }
  SECTION("a truncated cloud") {
    auto c = organizedCloud(640, 480, 1.5f);
    c.data.resize(c.data.size() / 2);
    const auto out = node.process(c, cam, good);
    CHECK_FALSE(out.ok);
    CHECK_THAT(out.error, Catch::Contains("data bytes"));
  }
  SECTION("a cloud without z") {
    auto c = organizedCloud(640, 480, 1.5f);
    c.fields[2].name = "w";
    CHECK_THAT(node.process(c, cam, good).error, Catch::Contains("no 'z' field"));
  }
  SECTION("a missing transform") {
    tf2::BufferCore tf;
    const auto odom = ros1::lookupOdometry(tf, "odom", "cam", ::ros::Time(5.0));
    CHECK_FALSE(odom.pose);
    CHECK_THAT(odom.problem, Catch::Contains("no transform odom -> cam"));
    const auto out = node.process(organizedCloud(640, 480, 1.5f), cam, odom);
    CHECK_FALSE(out.ok);
    CHECK_THAT(nlohmann::json::parse(out.status_json)["message"].get<std::string>(),
               Catch::Contains("no transform odom -> cam"));
  }
  SECTION("a NaN pose on tf is refused by tf2 and reported as a missing transform") {
    tf2::BufferCore tf;
    geometry_msgs::TransformStamped ts;
    ts.header.frame_id = "odom";
    ts.child_frame_id = "cam";
    ts.header.stamp = ::ros::Time(5.0);
    ts.transform.rotation.w = 1.0;
    ts.transform.translation.x = std::numeric_limits<double>::quiet_NaN();
    CHECK_FALSE(tf.setTransform(ts, "test"));
    const auto odom = ros1::lookupOdometry(tf, "odom", "cam", ts.header.stamp);
    CHECK_FALSE(odom.pose);
    CHECK_FALSE(node.process(organizedCloud(640, 480, 1.5f), cam, odom).ok);
  }
  SECTION("a NaN pose in nav_msgs/Odometry") {
    nav_msgs::Odometry m;
    m.header.frame_id = "odom";
    m.child_frame_id = "base_footprint";
    m.pose.pose.orientation.w = std::numeric_limits<double>::quiet_NaN();
    const auto odom = ros1::odometryFromMessage(m, Pose::Identity());
    CHECK_FALSE(odom.pose);
    CHECK_THAT(odom.problem, Catch::Contains("nav_msgs/Odometry (odom -> base_footprint"));
    const auto out = node.process(organizedCloud(640, 480, 1.5f), cam, odom);
    CHECK_FALSE(out.ok);
    CHECK_THAT(out.error, Catch::Contains("non-finite"));
  }
  SECTION("a pose with a non-orthonormal rotation") {
    ros1::OdometryLookup bad;
    bad.pose = Pose::Identity();
    bad.pose->linear() *= 2.0;
    CHECK_THAT(node.process(organizedCloud(640, 480, 1.5f), cam, bad).error, Catch::Contains("orthonormal"));
  }
  // Whatever was rejected, the propagator never saw it: the next good cloud is a first frame.
  CHECK(node.stats().rejected == 1);
  CHECK(node.stats().processed == 0);
  CHECK(node.propagator().framesProcessed() == 0);
  const auto ds = io::Dataset::open(kMockup);
  sensor_msgs::PointCloud2 first;
  {
    TempFile bag_file("one.bag");
    ros1::RosbagExportOptions o;
    o.frames = 1;
    ros1::exportRosbag(ds, bag_file.path.string(), o);
    rosbag::Bag bag(bag_file.path.string());
    for (const auto& m : rosbag::View(bag))
      if (const auto c = m.instantiate<sensor_msgs::PointCloud2>()) first = *c;
  }
  ros1::OdometryLookup odom;
  odom.pose = ds.odometry(0);
  const auto out = node.process(first, ds.camera(), odom);
  REQUIRE(out.ok);
  CHECK(out.result.index == 0);
  CHECK(out.result.status == FrameStatus::Ok);
}

TEST_CASE("a first cloud with no wall is an error status and the next cloud starts again", "[ros]") {
  ros1::FrameProcessor node(toolParams());
  ros1::OdometryLookup odom;
  odom.pose = Pose::Identity();
  auto empty = organizedCloud(640, 480, std::numeric_limits<float>::quiet_NaN());
  const auto out = node.process(empty, CameraIntrinsics{}, odom);
  CHECK_FALSE(out.ok);
  CHECK(nlohmann::json::parse(out.status_json)["status"] == "error");
  CHECK(node.propagator().framesProcessed() == 0);
  const auto progress = nlohmann::json::parse(node.progressJson());
  CHECK(progress["rejected"] == 1);
  CHECK(progress["last_status"] == "error");
}

TEST_CASE("a depth image through an organized PointCloud2 and back is the same image, RGB included", "[ros]") {
  // demoseg_sim_youbot publishes the simulator's depth as a Kinect driver's cloud and demolish --ros reads it
  // back: every raw value 1..65535 (float32 keeps 24 bits, so rounding z * scale recovers d) and no reading.
  CameraIntrinsics cam;
  cam.width = 256;
  cam.height = 257;
  cam.fx = cam.fy = 300;
  cam.cx = 127.5;
  cam.cy = 128;
  DepthImage d(cam.width, cam.height);
  RgbImage rgb(cam.width, cam.height, 3);
  for (std::size_t i = 0; i < d.data.size(); ++i) {
    d.data[i] = static_cast<std::uint16_t>(i % 65536);  // 0 (no reading) to 65535, each value once at least
    for (int c = 0; c < 3; ++c) rgb.data[3 * i + c] = static_cast<std::uint8_t>((i * (c + 7)) & 0xFF);
  }
  const sensor_msgs::PointCloud2 cloud = ros1::depthCloud(d, rgb, cam);
  CHECK(cloud.height == 257);
  CHECK(ros1::checkCloud(cloud, cam).empty());
  // The points are the camera's back-projection.
  sensor_msgs::PointCloud2ConstIterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
  x += 1000 * 256 % d.data.size();
  y += 1000 * 256 % d.data.size();
  z += 1000 * 256 % d.data.size();
  const std::size_t i = 1000 * 256 % d.data.size();
  const int u = int(i % 256), v = int(i / 256);
  CHECK(*z == Approx(d.data[i] / cam.depth_scale).epsilon(1e-7));
  CHECK(*x == Approx((u - cam.cx) * *z / cam.fx).epsilon(1e-6));
  CHECK(*y == Approx((v - cam.cy) * *z / cam.fy).epsilon(1e-6));
  RgbImage back_rgb;
  const DepthImage back = ros1::cloudDepth(cloud, cam, &back_rgb);
  CHECK(back.data == d.data);
  CHECK(back_rgb.data == rgb.data);
  // Without RGB: no rgb field, and an empty image back.
  const sensor_msgs::PointCloud2 bare = ros1::depthCloud(d, RgbImage{}, cam);
  CHECK(bare.point_step == 12);
  RgbImage none;
  CHECK(ros1::cloudDepth(bare, cam, &none).data == d.data);
  CHECK(none.empty());
  // A cloud of another camera is refused with checkCloud's reason.
  CameraIntrinsics other = cam;
  other.width = 320;
  CHECK_THROWS_WITH(ros1::cloudDepth(cloud, other), Catch::Contains("the cloud is 256x257, the camera 320x257"));
  CHECK_THROWS_AS(ros1::depthCloud(d, rgb, other), ParameterError);
}
