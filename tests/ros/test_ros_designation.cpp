// Laser designation through the processor demoseg_node runs (issue 10 item 1: the designated obstacles on
// demoseg/markers): a simulated designation episode (paper Sect. 5: the robot stands still, the supervisor
// points), each frame as the organized XYZRGB cloud a Kinect driver publishes, against the library's
// Designator on the same depth and RGB (what `demoseg designate` runs).
#include <catch2/catch.hpp>

#include <filesystem>
#include <iostream>
#include <set>

#include <nlohmann/json.hpp>

#include "demoseg/core/error.hpp"
#include "demoseg/hri/designator.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/ros/depth_cloud.hpp"
#include "demoseg/ros/frame_processor.hpp"
#include "demoseg/sim/simulate.hpp"

namespace fs = std::filesystem;
using namespace demoseg;

namespace {

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("demoseg-ros-designation-" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

Eigen::Vector3d vec(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

}  // namespace

TEST_CASE("designation in the node's processor: the library's way-points and primitives, kept in the odometry "
          "frame and drawn as markers",
          "[ros][hri]") {
  TempDir dir;
  sim::SimulateParams sp;
  sp.scenario = "designation";
  sp.frames = 450;  // 15 s at 30 Hz: seed 2 forms 4 way-points and closes them into a no-go region
  sp.seed = 2;
  sp.out = dir.path.string();
  sim::simulate(sp);
  const auto ds = io::Dataset::open(sp.out);
  REQUIRE(ds.hasRgb());

  hri::Designator library(ds.camera());
  std::vector<hri::Waypoint> lib_waypoints;
  std::vector<hri::DesignatedPrimitive> lib_primitives;
  ros1::DesignationOptions options;
  int acknowledged = 0;
  options.on_waypoint = [&](const hri::Waypoint&) { ++acknowledged; };
  auto params = variantParams("odom-refined");
  params.setSeed(42);
  ros1::FrameProcessor node(params, {}, options);

  std::vector<nlohmann::json> waypoint_events, sequence_events;
  visualization_msgs::MarkerArray last_markers;
  std::vector<Pose> T_odom_camera;  // the processor's pose of each frame in odom (frame 0's odometry x pose)
  for (std::size_t k = 0; k < ds.size(); ++k) {
    const auto rgb = *ds.rgb(k);
    const auto depth = ds.depth(k);
    const auto f = library.process(static_cast<int>(k), ds.timestamp(k), rgb, depth);
    if (f.waypoint) lib_waypoints.push_back(*f.waypoint);
    for (const auto& s : f.sequences)
      if (s.primitive) lib_primitives.push_back(*s.primitive);

    auto cloud = ros1::depthCloud(depth, rgb, ds.camera());
    cloud.header.stamp = ::ros::Time(ds.timestamp(k));
    cloud.header.frame_id = "camera_rgb_optical_frame";
    ros1::OdometryLookup odom;
    odom.pose = ds.odometry(k);
    const auto out = node.process(cloud, ds.camera(), odom);
    INFO("frame " << k << ": " << out.status_json);
    REQUIRE(out.ok);
    const auto status = nlohmann::json::parse(out.status_json);
    REQUIRE(status.contains("designation"));
    if (out.result.status != FrameStatus::Lost) CHECK(status["designation"]["status"] == hri::toString(f.spot.status));
    T_odom_camera.push_back(ds.odometry(0) * out.result.pose);
    for (const auto& e : out.designation_events) {
      const auto j = nlohmann::json::parse(e);
      CHECK(j["input"] == k);
      (j["event"] == "waypoint" ? waypoint_events : sequence_events).push_back(j);
    }
    last_markers = out.markers;
  }

  // The same way-points as the library, formed in the same frames, each acknowledged once.
  INFO(lib_waypoints.size() << " way-points, " << lib_primitives.size() << " primitives from the library");
  REQUIRE(lib_waypoints.size() >= 2);
  REQUIRE(!lib_primitives.empty());
  REQUIRE(waypoint_events.size() == lib_waypoints.size());
  CHECK(acknowledged == static_cast<int>(lib_waypoints.size()));
  const auto& kept = node.designated();
  REQUIRE(kept.waypoints.size() == lib_waypoints.size());
  for (std::size_t i = 0; i < lib_waypoints.size(); ++i) {
    const auto& w = waypoint_events[i]["waypoint"];
    CHECK(w["frame"] == lib_waypoints[i].frame);
    // Identical input (the depth and RGB round trip through the cloud is exact), identical result.
    CHECK((vec(w["point"]) - lib_waypoints[i].point).norm() < 1e-9);
    // In odom through the processor's pose of that frame, and back into any later frame's camera.
    const Pose& T = T_odom_camera.at(static_cast<std::size_t>(lib_waypoints[i].frame));
    CHECK((kept.waypoints[i] - T * lib_waypoints[i].point).norm() < 1e-9);
    CHECK((vec(waypoint_events[i]["point_odom"]) - kept.waypoints[i]).norm() < 1e-9);
    // The robot stands still: the registered pose is the odometry to within registration noise (2 mm is
    // 0.08 deg at the 1.5 m standoff), so the way-point stays where it was pointed at.
    CHECK((kept.waypoints[i] - ds.odometry(0) * lib_waypoints[i].point).norm() < 2e-3);
  }
  std::size_t primitive_events = 0;
  for (const auto& e : sequence_events) primitive_events += e["event"] == "primitive";
  REQUIRE(primitive_events == lib_primitives.size());
  REQUIRE(kept.primitives.size() == lib_primitives.size());

  // The markers of the last cloud: the designated obstacles in its frame, beside the plane and obstacles.
  std::size_t cylinders = 0, outlines = 0, spheres = 0, tube_segments = 0, polygons = 0;
  for (const auto& p : lib_primitives) {
    if (p.kind == hri::PrimitiveKind::WalledInTube)
      tube_segments += p.points.size() - 1;
    else
      ++polygons;
  }
  std::set<std::pair<std::string, int>> ids;
  const Pose T_camera_odom = T_odom_camera.back().inverse();
  std::size_t segment = 0;
  for (const auto& m : last_markers.markers) {
    if (m.action == visualization_msgs::Marker::DELETEALL) continue;
    CHECK(ids.insert({m.ns, m.id}).second);  // rviz replaces a marker of the same ns and id
    CHECK(m.header.frame_id == "camera_rgb_optical_frame");
    if (m.ns != "demoseg/designated") continue;
    if (m.type == visualization_msgs::Marker::CYLINDER) {
      ++cylinders;
      // Segment `segment` of the tubes, at its midpoint in this camera's frame, with the tube's diameter.
      std::size_t s = segment++;
      for (const auto& p : kept.primitives) {
        if (p.kind != hri::PrimitiveKind::WalledInTube) continue;
        if (s + 1 < p.points.size()) {
          const Eigen::Vector3d mid = T_camera_odom * (0.5 * (p.points[s] + p.points[s + 1]));
          CHECK((Eigen::Vector3d(m.pose.position.x, m.pose.position.y, m.pose.position.z) - mid).norm() < 1e-9);
          CHECK(m.scale.x == Approx(2.0 * p.radius_m));
          CHECK(m.scale.z == Approx((p.points[s + 1] - p.points[s]).norm()));
          break;
        }
        s -= p.points.size() - 1;
      }
    }
    outlines += m.type == visualization_msgs::Marker::LINE_STRIP;
    if (m.type == visualization_msgs::Marker::SPHERE_LIST) {
      ++spheres;
      CHECK(m.points.size() == lib_waypoints.size());
    }
  }
  std::cout << "designation through the processor: " << ds.size() << " frames, " << lib_waypoints.size()
            << " way-points, " << lib_primitives.size() << " primitive(s) (" << tube_segments << " tube segments, "
            << polygons << " no-go regions), " << sequence_events.size() << " sequence(s) ended\n";
  CHECK(cylinders == tube_segments);
  CHECK(outlines == polygons);
  CHECK(spheres == 1);
}

TEST_CASE("designated markers: a cylinder per tube segment and a closed outline per region, in the cloud's frame",
          "[ros][hri]") {
  ros1::Designated d;
  hri::DesignatedPrimitive tube;
  tube.kind = hri::PrimitiveKind::WalledInTube;
  tube.radius_m = 0.015;
  tube.points = {{0.0, 0.0, 2.0}, {0.3, 0.0, 2.0}, {0.3, 0.4, 2.0}};  // odom frame
  hri::DesignatedPrimitive region;
  region.kind = hri::PrimitiveKind::NoGoRegion;
  region.points = {{0.0, 0.0, 1.9}, {0.1, 0.0, 1.9}, {0.1, 0.1, 1.9}};
  d.primitives = {tube, region};
  d.waypoints = {{0.0, 0.0, 1.98}, {0.3, 0.0, 1.98}};
  // A camera turned 30 degrees about y and moved: every point must come out as T_camera_odom * p.
  Pose T_camera_odom = Pose::Identity();
  T_camera_odom.linear() = Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_camera_odom.translation() = Eigen::Vector3d(0.2, -0.1, 0.5);
  std_msgs::Header h;
  h.frame_id = "camera";
  visualization_msgs::MarkerArray a;
  ros1::appendDesignatedMarkers(a, h, d, T_camera_odom, {});
  REQUIRE(a.markers.size() == 4);  // 2 tube segments, 1 outline, 1 sphere list
  auto pos = [](const geometry_msgs::Point& p) { return Eigen::Vector3d(p.x, p.y, p.z); };
  for (int s = 0; s < 2; ++s) {
    const auto& m = a.markers[static_cast<std::size_t>(s)];
    CHECK(m.type == visualization_msgs::Marker::CYLINDER);
    const Eigen::Vector3d u = T_camera_odom * tube.points[s], v = T_camera_odom * tube.points[s + 1];
    CHECK((pos(m.pose.position) - 0.5 * (u + v)).norm() < 1e-12);
    // rviz's cylinder axis is the marker's local z
    const Eigen::Quaterniond q(m.pose.orientation.w, m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z);
    CHECK((q * Eigen::Vector3d::UnitZ() - (v - u).normalized()).norm() < 1e-9);
    CHECK(m.scale.x == Approx(0.03));
    CHECK(m.scale.z == Approx((v - u).norm()));
    CHECK(m.ns == "demoseg/designated");
    CHECK(m.header.frame_id == "camera");
  }
  const auto& outline = a.markers[2];
  CHECK(outline.type == visualization_msgs::Marker::LINE_STRIP);
  REQUIRE(outline.points.size() == 4);  // closed: back to the first corner
  CHECK((pos(outline.points[3]) - pos(outline.points[0])).norm() < 1e-12);
  CHECK((pos(outline.points[1]) - T_camera_odom * region.points[1]).norm() < 1e-12);
  const auto& spheres = a.markers[3];
  CHECK(spheres.type == visualization_msgs::Marker::SPHERE_LIST);
  REQUIRE(spheres.points.size() == 2);
  CHECK((pos(spheres.points[1]) - T_camera_odom * d.waypoints[1]).norm() < 1e-12);
  std::set<int> ids;
  for (const auto& m : a.markers) ids.insert(m.id);
  CHECK(ids.size() == a.markers.size());
}

TEST_CASE("designation skips a depth-only cloud with a status, and can be switched off", "[ros][hri]") {
  CameraIntrinsics cam;
  const DepthImage depth(cam.width, cam.height, 1, 7500);  // a flat wall 1.5 m away (5000 units a metre)
  auto cloud = ros1::depthCloud(depth, RgbImage{}, cam);
  cloud.header.frame_id = "camera";
  ros1::OdometryLookup odom;
  odom.pose = Pose::Identity();
  {
    ros1::FrameProcessor node;
    const auto out = node.process(cloud, cam, odom);
    REQUIRE(out.ok);
    CHECK(nlohmann::json::parse(out.status_json)["designation"]["status"] == "no_rgb");
  }
  {
    ros1::DesignationOptions off;
    off.enabled = false;
    ros1::FrameProcessor node(variantParams("odom-refined"), {}, off);
    const auto out = node.process(cloud, cam, odom);
    REQUIRE(out.ok);
    CHECK_FALSE(nlohmann::json::parse(out.status_json).contains("designation"));
  }
  {
    ros1::DesignationOptions bad;
    bad.params.dwell.time_s = 5.0;  // outside the paper's 2-3 s
    CHECK_THROWS_AS(ros1::FrameProcessor(variantParams("odom-refined"), {}, bad), ParameterError);
  }
}
