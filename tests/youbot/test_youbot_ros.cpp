// demoseg::youbot's ROS backend (issue 10, item 2): brics_actuator generated from its published definitions
// is wire-compatible with the youBot driver (md5sums), joint commands are clamped to the driver's limits, and
// a stale odom stops the base (on a loopback master started by this test).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <atomic>
#include <filesystem>
#include <iostream>
#include <limits>

#include <geometry_msgs/Twist.h>
#include <ros/ros.h>

#include "demoseg/core/error.hpp"
#include "demoseg/youbot/ros_robot.hpp"
#include "demoseg/youbot/youbot_ros.hpp"
#include "../ros/loopback.hpp"

using namespace demoseg;
namespace fs = std::filesystem;

TEST_CASE("brics_actuator messages have the md5sums the youBot driver publishes", "[youbot]") {
  // The values of brics_actuator's generated code (the youbot stack's ROS 1 release): a different md5sum and
  // roscpp refuses the connection to the driver.
  CHECK(std::string(ros::message_traits::MD5Sum<brics_actuator::JointPositions>::value()) ==
        "2b7638f5c85f5257bef140a00cd0eec3");
  CHECK(std::string(ros::message_traits::DataType<brics_actuator::JointPositions>::value()) ==
        "brics_actuator/JointPositions");
}

TEST_CASE("a JointPositions command round-trips through roscpp's serialization", "[youbot]") {
  robot::JointVector q;
  q << 2.9, 1.1, -2.5, 1.7, 2.9;
  const auto m = youbot::jointPositions(q, ros::Time(12, 500));
  REQUIRE(m.positions.size() == 5);
  std::vector<std::uint8_t> buf(ros::serialization::serializationLength(m));
  ros::serialization::OStream out(buf.data(), static_cast<std::uint32_t>(buf.size()));
  ros::serialization::serialize(out, m);
  brics_actuator::JointPositions back;
  ros::serialization::IStream in(buf.data(), static_cast<std::uint32_t>(buf.size()));
  ros::serialization::deserialize(in, back);
  for (int j = 0; j < 5; ++j) {
    CHECK(back.positions[j].joint_uri == "arm_joint_" + std::to_string(j + 1));
    CHECK(back.positions[j].unit == "rad");
    CHECK(back.positions[j].value == q[j]);
    CHECK(back.positions[j].timeStamp == ros::Time(12, 500));
  }
}

TEST_CASE("REP 103 poses and the library's axes convert both ways", "[youbot]") {
  // A base 1 m forward and 0.5 m to the left in odom, turned 30 deg counter-clockwise (seen from above).
  Pose ros = Pose::Identity();
  ros.translation() = Eigen::Vector3d(1.0, 0.5, 0.0);
  ros.linear() = Eigen::AngleAxisd(30 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Pose lib = youbot::fromRep103(ros);
  // Library: x right, y down, z forward: 1 m forward is z = 1, 0.5 m left is x = -0.5; counter-clockwise
  // from above turns forward (+z) toward the left (-x): yaw about +y (down) of -30 deg.
  CHECK(lib.translation().isApprox(Eigen::Vector3d(-0.5, 0.0, 1.0), 1e-12));
  const Eigen::Vector3d fwd = lib.linear() * Eigen::Vector3d::UnitZ();
  CHECK(fwd.x() == Approx(-std::sin(30 * M_PI / 180)));
  CHECK(fwd.z() == Approx(std::cos(30 * M_PI / 180)));
  CHECK(fwd.y() == Approx(0).margin(1e-12));
  CHECK(youbot::toRep103(lib).matrix().isApprox(ros.matrix(), 1e-12));
}

TEST_CASE("a simulator's truth message is parsed, and a malformed one is refused by field", "[youbot]") {
  const std::string good = R"({"stamp": 12.5, "last_push": {"pushed": 2, "fallen": 1, "blocked": 0, "walled_in": 0,
    "removed_area_m2": 0.0063}, "true_progress": 0.25, "base": [0.1, -0.8, 0.05], "wall_plane": [0, 0, -1, 0],
    "removable_bricks": 57, "demolished_bricks": 9, "collisions": 0, "walled_in_pushes": 0})";
  const auto s = youbot::RosSimTruth::parse(good);
  CHECK(s.stamp == 12.5);
  CHECK(s.last.pushed == 2);
  CHECK(s.last.removed_area_m2 == Approx(0.0063));
  CHECK(s.base.translation().isApprox(Eigen::Vector3d(0.1, 0, -0.8)));
  CHECK(s.removable == 57);
  CHECK_THROWS_WITH(youbot::RosSimTruth::parse(R"({"stamp": 1})"), Catch::Contains("last_push"));
  CHECK_THROWS_AS(youbot::RosSimTruth::parse("not json"), DataError);
  std::string short_base = good;
  short_base.replace(short_base.find("[0.1, -0.8, 0.05]"), 17, "[0.1]");
  CHECK_THROWS_WITH(youbot::RosSimTruth::parse(short_base), Catch::Contains("'base' must hold x, z, yaw"));
}

TEST_CASE("the ROS robot's parameters are checked by name", "[youbot]") {
  youbot::RosRobotParams p;
  CHECK_NOTHROW(p.validate());
  p.max_linear_mps = 0;
  CHECK_THROWS_WITH(p.validate(), Catch::Contains("max_linear_mps"));
  p = {};
  p.arm_blend_rad = 0.001;
  CHECK_THROWS_WITH(p.validate(), Catch::Contains("arm_blend_rad"));
  p = {};
  p.cloud_topic.clear();
  CHECK_THROWS_AS(p.validate(), ParameterError);
}

TEST_CASE("arm commands are clamped to the driver's joint limits", "[youbot]") {
  const auto l = youbot::driverJointLimits();
  // The driver's limits lie inside the URDF's hard limits.
  const auto urdf = robot::urdfJointLimits();
  for (int j = 0; j < 5; ++j) {
    CHECK(l.lower[j] >= urdf.lower[j] - 1e-6);
    CHECK(l.upper[j] <= urdf.upper[j] + 1e-6);
  }
  robot::JointVector q;
  q << -1.0, 3.0, 0.5, 1.0, 7.0;
  int clamped = 0;
  const auto c = youbot::clampToDriver(q, &clamped);
  CHECK(clamped == 4);
  CHECK(c[0] == l.lower[0]);
  CHECK(c[1] == l.upper[1]);
  CHECK(c[2] == l.upper[2]);
  CHECK(c[3] == 1.0);
  CHECK(c[4] == l.upper[4]);
  CHECK(youbot::jointPositions(q, ros::Time(1)).positions[4].value == l.upper[4]);
  q[2] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(youbot::jointPositions(q, ros::Time(1)), ParameterError);
}

TEST_CASE("a stale odom stops the base, fresh odom lets it move", "[youbot][loopback]") {
  ros::NodeHandle nh;
  std::atomic<int> twists{0};
  std::atomic<double> last_vx{-1.0};
  auto sub = nh.subscribe<geometry_msgs::Twist>("cmd_vel", 20, [&](const geometry_msgs::Twist::ConstPtr& t) {
    last_vx = t->linear.x;
    ++twists;
  });
  auto odom_pub = nh.advertise<nav_msgs::Odometry>("odom", 5);
  ros::AsyncSpinner spinner(2);
  spinner.start();
  youbot::YoubotRos bot(nh);
  for (int i = 0; i < 200 && (odom_pub.getNumSubscribers() == 0 || sub.getNumPublishers() == 0); ++i)
    ros::WallDuration(0.05).sleep();
  REQUIRE(odom_pub.getNumSubscribers() > 0);

  // No odometry yet: refused, a zero twist sent.
  CHECK_FALSE(bot.setBaseVelocity(0.1, 0, 0));
  nav_msgs::Odometry odom;
  odom.header.frame_id = "odom";
  odom.child_frame_id = "base_footprint";
  odom.pose.pose.orientation.w = 1.0;
  odom_pub.publish(odom);
  for (int i = 0; i < 100 && !bot.odometryFresh(); ++i) ros::WallDuration(0.01).sleep();
  REQUIRE(bot.odometryFresh());
  CHECK(bot.setBaseVelocity(0.1, 0, 0));
  for (int i = 0; i < 100 && last_vx != 0.1; ++i) ros::WallDuration(0.01).sleep();
  CHECK(last_vx == 0.1);
  // Odometry stops coming: within 0.5 s + a watchdog period the base gets a zero twist.
  for (int i = 0; i < 200 && bot.staleStops() == 0; ++i) ros::WallDuration(0.01).sleep();
  CHECK(bot.staleStops() == 1);
  for (int i = 0; i < 100 && last_vx != 0.0; ++i) ros::WallDuration(0.01).sleep();
  CHECK(last_vx == 0.0);
  CHECK_FALSE(bot.odometryFresh());
  CHECK_FALSE(bot.setBaseVelocity(0.1, 0, 0));
  // A NaN pose is no odometry either.
  odom.pose.pose.position.x = std::numeric_limits<double>::quiet_NaN();
  odom_pub.publish(odom);
  ros::WallDuration(0.2).sleep();
  CHECK_FALSE(bot.odometryFresh());
  CHECK_FALSE(bot.setBaseVelocity(0.1, 0, 0));
  spinner.stop();
}

int main(int argc, char** argv) {
  const std::string rosmaster = DEMOSEG_ROSMASTER;
  if (rosmaster.empty() || !fs::exists(rosmaster)) {
    std::cout << "SKIPPED: rosmaster not found (apt-get install python3-rosmaster); the youBot ROS tests need it\n";
    return 77;
  }
  const auto dir = (fs::temp_directory_path() / ("demoseg-youbot-" + std::to_string(::getpid()))).string();
  fs::create_directories(dir);
  int rc = 1;
  {
    test::LoopbackMaster master(rosmaster, dir);
    int ros_argc = 1;
    ros::init(ros_argc, argv, "demoseg_youbot_test", ros::init_options::NoSigintHandler);
    rc = Catch::Session().run(argc, argv);
    ros::shutdown();
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  return rc;
}
