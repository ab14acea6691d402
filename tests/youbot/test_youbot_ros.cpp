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
