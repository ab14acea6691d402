#pragma once
// demoseg::youbot's ROS 1 backend (issue 10, item 2; docs/ros.md): the youBot's own ROS driver
// (youbot_driver_ros_interface) spoken as it is: cmd_vel (geometry_msgs/Twist), odom (nav_msgs/Odometry),
// arm_1/arm_controller/position_command (brics_actuator/JointPositions) and arm_1/joint_states
// (sensor_msgs/JointState). brics_actuator is not in Debian: its messages are generated at build time from
// the published .msg definitions (src/youbot/msg) with Debian's gencpp, so they are wire-compatible with the
// driver (a test checks the md5sums against the published ones).
//
// youbot::RosRobot (ros_robot.hpp) drives the autonomy's closed loop through this layer.
#include <mutex>
#include <optional>
#include <string>

#include <brics_actuator/JointPositions.h>
#include <nav_msgs/Odometry.h>
#include <ros/node_handle.h>
#include <sensor_msgs/JointState.h>

#include "demoseg/robot/youbot.hpp"

namespace demoseg::youbot {

/// The joint limits the youBot driver accepts (rad; youbot_driver's manipulator configuration), a little
/// inside the URDF's hard limits (robot::urdfJointLimits()).
robot::JointLimits driverJointLimits();
/// `q` clamped into driverJointLimits(); `clamped` counts the joints that were moved.
robot::JointVector clampToDriver(const robot::JointVector& q, int* clamped = nullptr);
/// The driver's position command: arm_joint_1..5 in "rad", clamped, stamped. Non-finite joints throw
/// ParameterError (a NaN must not reach the arm).
brics_actuator::JointPositions jointPositions(const robot::JointVector& q, const ::ros::Time& stamp);

struct YoubotRosParams {
  std::string cmd_vel = "cmd_vel";
  std::string odom = "odom";
  std::string arm_command = "arm_1/arm_controller/position_command";
  std::string joint_states = "arm_1/joint_states";
  double odom_timeout_s = 0.5;     ///< older odometry is stale: the base is stopped
  double watchdog_period_s = 0.05; ///< how often a moving base checks its odometry
};

class YoubotRos {
 public:
  explicit YoubotRos(ros::NodeHandle nh, YoubotRosParams params = {});
  ~YoubotRos();

  /// Base velocity in the base frame (m/s forward, m/s left, rad/s counter-clockwise, REP 103). Refused (a zero
  /// Twist is sent instead, false returned, an ERROR logged) while odometry is stale or non-finite; the
  /// watchdog also stops a moving base as soon as odometry goes stale.
  bool setBaseVelocity(double vx, double vy, double wz);
  void stopBase();
  /// Sends the clamped position command; returns what was sent.
  robot::JointVector commandArm(const robot::JointVector& q);

  bool odometryFresh() const;
  std::optional<nav_msgs::Odometry> odometry() const;
  /// The arm's five joints from the last joint_states (by name arm_joint_1..5), if all were present.
  std::optional<robot::JointVector> armJoints() const;
  std::size_t staleStops() const;  ///< times the base was stopped for stale odometry
  std::size_t jointStatesReceived() const;  ///< joint_states messages so far

 private:
  void onOdom(const nav_msgs::Odometry::ConstPtr& m);
  void onJoints(const sensor_msgs::JointState::ConstPtr& m);
  void watchdog(const ros::WallTimerEvent&);
  bool freshLocked() const;
  void publishTwist(double vx, double vy, double wz);

  YoubotRosParams p_;
  ros::NodeHandle nh_;
  ros::Publisher cmd_vel_, arm_;
  mutable std::mutex mutex_;
  std::optional<nav_msgs::Odometry> odom_;
  ros::WallTime odom_received_;
  std::optional<sensor_msgs::JointState> joints_;
  bool moving_ = false;
  std::size_t stale_stops_ = 0, joint_states_ = 0;
  // Last, so destroyed first: a callback of roscpp's spinner threads must not run into members already gone.
  ros::Subscriber odom_sub_, joints_sub_;
  ros::WallTimer timer_;
};

}  // namespace demoseg::youbot
