#include "demoseg/youbot/youbot_ros.hpp"

#include <cmath>

#include <geometry_msgs/Twist.h>
#include <ros/ros.h>

#include "demoseg/core/error.hpp"

namespace demoseg::youbot {

robot::JointLimits driverJointLimits() {
  robot::JointLimits l;
  // youbot_driver's manipulator limits, as the driver's users quote them (rad).
  l.lower << 0.0100692, 0.0100692, -5.02655, 0.0221239, 0.110619;
  l.upper << 5.84014, 2.61799, -0.015708, 3.4292, 5.64159;
  return l;
}

robot::JointVector clampToDriver(const robot::JointVector& q, int* clamped) {
  const auto l = driverJointLimits();
  const robot::JointVector c = q.cwiseMax(l.lower).cwiseMin(l.upper);
  if (clamped) *clamped = static_cast<int>((c.array() != q.array()).count());
  return c;
}

brics_actuator::JointPositions jointPositions(const robot::JointVector& q, const ::ros::Time& stamp) {
  if (!q.allFinite()) throw ParameterError("youBot arm command: a joint position is not finite");
  const robot::JointVector c = clampToDriver(q);
  brics_actuator::JointPositions m;
  for (int j = 0; j < robot::kArmJoints; ++j) {
    brics_actuator::JointValue v;
    v.timeStamp = stamp;
    v.joint_uri = "arm_joint_" + std::to_string(j + 1);
    v.unit = "rad";  // boost::units' name for radians, which the driver checks
    v.value = c[j];
    m.positions.push_back(v);
  }
  return m;
}

YoubotRos::YoubotRos(ros::NodeHandle nh, YoubotRosParams params) : p_(std::move(params)), nh_(nh) {
  cmd_vel_ = nh_.advertise<geometry_msgs::Twist>(p_.cmd_vel, 1);
  arm_ = nh_.advertise<brics_actuator::JointPositions>(p_.arm_command, 1);
  odom_sub_ = nh_.subscribe(p_.odom, 10, &YoubotRos::onOdom, this);
  joints_sub_ = nh_.subscribe(p_.joint_states, 10, &YoubotRos::onJoints, this);
  timer_ = nh_.createWallTimer(ros::WallDuration(p_.watchdog_period_s), &YoubotRos::watchdog, this);
}

YoubotRos::~YoubotRos() {
  timer_.stop();
  publishTwist(0, 0, 0);
}

void YoubotRos::onOdom(const nav_msgs::Odometry::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  odom_ = *m;
  odom_received_ = ros::WallTime::now();
}

void YoubotRos::onJoints(const sensor_msgs::JointState::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  joints_ = *m;
  ++joint_states_;
}

std::size_t YoubotRos::jointStatesReceived() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return joint_states_;
}

bool YoubotRos::freshLocked() const {
  if (!odom_) return false;
  const auto& p = odom_->pose.pose;
  if (!std::isfinite(p.position.x) || !std::isfinite(p.position.y) || !std::isfinite(p.position.z) ||
      !std::isfinite(p.orientation.x) || !std::isfinite(p.orientation.y) || !std::isfinite(p.orientation.z) ||
      !std::isfinite(p.orientation.w))
    return false;
  return (ros::WallTime::now() - odom_received_).toSec() <= p_.odom_timeout_s;
}

bool YoubotRos::odometryFresh() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return freshLocked();
}

std::optional<nav_msgs::Odometry> YoubotRos::odometry() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return odom_;
}

std::optional<robot::JointVector> YoubotRos::armJoints() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!joints_) return std::nullopt;
  robot::JointVector q;
  for (int j = 0; j < robot::kArmJoints; ++j) {
    const std::string name = "arm_joint_" + std::to_string(j + 1);
    bool found = false;
    for (std::size_t i = 0; i < joints_->name.size() && i < joints_->position.size(); ++i)
      if (joints_->name[i] == name) {
        q[j] = joints_->position[i];
        found = true;
      }
    if (!found) return std::nullopt;
  }
  return q;
}

std::size_t YoubotRos::staleStops() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stale_stops_;
}

void YoubotRos::publishTwist(double vx, double vy, double wz) {
  geometry_msgs::Twist t;
  t.linear.x = vx;
  t.linear.y = vy;
  t.angular.z = wz;
  cmd_vel_.publish(t);
}

bool YoubotRos::setBaseVelocity(double vx, double vy, double wz) {
  bool fresh;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fresh = freshLocked() && std::isfinite(vx) && std::isfinite(vy) && std::isfinite(wz);
    moving_ = fresh && (vx != 0 || vy != 0 || wz != 0);
  }
  if (!fresh) {
    ROS_ERROR("youbot: base command refused (odometry on %s stale for > %.2f s, absent or non-finite, or a "
              "non-finite command): base stopped",
              nh_.resolveName(p_.odom).c_str(), p_.odom_timeout_s);
    publishTwist(0, 0, 0);
    return false;
  }
  publishTwist(vx, vy, wz);
  return true;
}

void YoubotRos::stopBase() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    moving_ = false;
  }
  publishTwist(0, 0, 0);
}

void YoubotRos::watchdog(const ros::WallTimerEvent&) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!moving_ || freshLocked()) return;
    moving_ = false;
    ++stale_stops_;
  }
  ROS_ERROR("youbot: odometry on %s older than %.2f s: base stopped", nh_.resolveName(p_.odom).c_str(),
            p_.odom_timeout_s);
  publishTwist(0, 0, 0);
}

robot::JointVector YoubotRos::commandArm(const robot::JointVector& q) {
  int clamped = 0;
  const auto c = clampToDriver(q, &clamped);
  if (clamped) ROS_WARN("youbot: %d arm joint(s) clamped to the driver's limits", clamped);
  arm_.publish(jointPositions(q, ros::Time::now()));
  return c;
}

}  // namespace demoseg::youbot
