// demoseg_sim_youbot: the simulator as the youBot's ROS driver and its Kinect (issue 10, item 3; docs/ros.md).
// It owns an autonomy::SimRobot (the mock-up wall, the youBot with its odometry error, the true world the
// arm is checked against) and speaks what youbot_driver_ros_interface and a Kinect driver speak:
//
//   in   cmd_vel (geometry_msgs/Twist)                    integrated between stops; a zero Twist, or none for
//                                                         ~cmd_timeout_s, stops the base. Each motion between
//                                                         stops is one SimRobot::moveBase of its end pose, so
//                                                         the odometry error is the simulator's own: the run's
//                                                         scale error while moving, the per-move noise at the stop
//   in   arm_1/arm_controller/position_command           the arm moves toward the newest command at
//        (brics_actuator/JointPositions)                  ~arm_speed_rad_s, state by state (SimRobot::moveArmToward):
//                                                         a touch stops it there (a protective stop) until park
//                                                         is commanded, which puts it back at park
//   out  odom (nav_msgs/Odometry) and tf odom -> base_footprint, at ~odom_rate_hz
//   out  arm_1/joint_states (sensor_msgs/JointState), at ~joint_state_rate_hz
//   out  camera/depth_registered/points and camera_info, at ~cloud_rate_hz while the base stands still and
//        the arm is parked (the renderer draws no robot, so no other cloud would be true), and the static tf
//        base_footprint -> the camera's optical frame
//   out  demoseg_sim/truth (std_msgs/String, JSON): the ground truth, for the log only, at 10 Hz
//
// Every parameter is private (~name) and written back, so `rosparam get /demoseg_sim_youbot` shows them.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>

#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Twist.h>
#include <nlohmann/json.hpp>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/String.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include <brics_actuator/JointPositions.h>
#include <nav_msgs/Odometry.h>

#include "demoseg/autonomy/sim_robot.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/ros/depth_cloud.hpp"
#include "demoseg/ros/frame_processor.hpp"
#include "demoseg/sim/robot.hpp"
#include "demoseg/youbot/ros_robot.hpp"

namespace demoseg::youbot {
namespace {

template <typename T>
T param(ros::NodeHandle& pnh, const std::string& name, T def) {
  T v;
  pnh.param<T>(name, v, def);
  pnh.setParam(name, v);
  return v;
}

geometry_msgs::Pose poseMsg(const Pose& T) {
  geometry_msgs::Pose p;
  const Eigen::Quaterniond q(T.linear());
  p.position.x = T.translation().x();
  p.position.y = T.translation().y();
  p.position.z = T.translation().z();
  p.orientation.x = q.x();
  p.orientation.y = q.y();
  p.orientation.z = q.z();
  p.orientation.w = q.w();
  return p;
}

class SimYoubotNode {
 public:
  SimYoubotNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : nh_(nh) {
    autonomy::SimRobotParams sp = autonomy::simWall(
        static_cast<std::uint64_t>(param<int>(pnh, "seed", 1)), param<double>(pnh, "wall_width", 0.0),
        param<double>(pnh, "wall_height", 0.0), param<int>(pnh, "tubes", -1), param<int>(pnh, "walled_in", 0));
    cloud_rate_hz_ = param<double>(pnh, "cloud_rate_hz", 10.0);
    odom_rate_hz_ = param<double>(pnh, "odom_rate_hz", 50.0);
    joint_rate_hz_ = param<double>(pnh, "joint_state_rate_hz", 100.0);
    arm_speed_ = param<double>(pnh, "arm_speed_rad_s", 1.5);
    cmd_timeout_s_ = param<double>(pnh, "cmd_timeout_s", 0.5);
    odom_frame_ = param<std::string>(pnh, "odom_frame", "odom");
    base_frame_ = param<std::string>(pnh, "base_frame", "base_footprint");
    camera_frame_ = param<std::string>(pnh, "camera_frame", "camera_depth_optical_frame");
    for (const auto& [v, name] : {std::pair{cloud_rate_hz_, "cloud_rate_hz"}, {odom_rate_hz_, "odom_rate_hz"},
                                  {joint_rate_hz_, "joint_state_rate_hz"}, {arm_speed_, "arm_speed_rad_s"},
                                  {cmd_timeout_s_, "cmd_timeout_s"}})
      if (!(v > 0) || !std::isfinite(v)) throw ParameterError(std::string("~") + name + " must be > 0");
    robot_ = std::make_unique<autonomy::SimRobot>(sp);

    odom_pub_ = nh.advertise<nav_msgs::Odometry>("odom", 10);
    joints_pub_ = nh.advertise<sensor_msgs::JointState>("arm_1/joint_states", 10);
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("camera/depth_registered/points", 1);
    info_pub_ = nh.advertise<sensor_msgs::CameraInfo>("camera/depth_registered/camera_info", 1);
    truth_pub_ = nh.advertise<std_msgs::String>("demoseg_sim/truth", 10);
    twist_sub_ = nh.subscribe("cmd_vel", 10, &SimYoubotNode::onTwist, this);
    arm_sub_ = nh.subscribe("arm_1/arm_controller/position_command", 10, &SimYoubotNode::onArm, this);

    geometry_msgs::TransformStamped mount;
    mount.header.stamp = ros::Time::now();
    mount.header.frame_id = base_frame_;
    mount.child_frame_id = camera_frame_;
    mount.transform = ros1::toTransform(mountToRep103(robot_->model().params().T_base_camera));
    static_tf_.sendTransform(mount);
    ROS_INFO("demoseg_sim_youbot: seed %d, %d removable bricks, %zu tubes; clouds at %.1f Hz while the base stands "
             "still, arm at %.2f rad/s",
             param<int>(pnh, "seed", 1), robot_->removableBricks(), robot_->world().tubes().size(), cloud_rate_hz_,
             arm_speed_);
  }

  void run() {
    ros::WallRate rate(200.0);
    ros::WallTime last = ros::WallTime::now();
    ros::WallTime next_odom = last, next_joints = last, next_cloud = last, next_truth = last;
    while (ros::ok()) {
      ros::spinOnce();
      const ros::WallTime now = ros::WallTime::now();
      const double dt = std::min(0.1, (now - last).toSec());
      last = now;
      // A render in flight reads the world: the base and the arm wait for it (as a driver's latency), while
      // odometry and joint_states keep flowing.
      if (render_.valid() && render_.wait_for(std::chrono::seconds(0)) == std::future_status::ready) publishCloud();
      if (!render_.valid()) {
        stepBase(now, dt);
        stepArm(dt);
      }
      if (now >= next_odom) {
        publishOdom();
        next_odom = now + ros::WallDuration(1.0 / odom_rate_hz_);
      }
      if (now >= next_joints) {
        publishJoints();
        next_joints = now + ros::WallDuration(1.0 / joint_rate_hz_);
      }
      if (now >= next_truth) {
        publishTruth();
        next_truth = now + ros::WallDuration(0.1);
      }
      if (!render_.valid() && idle() && now >= next_cloud) {
        startRender();
        next_cloud = now + ros::WallDuration(1.0 / cloud_rate_hz_);
      }
      rate.sleep();
    }
  }

 private:
  void onTwist(const geometry_msgs::Twist::ConstPtr& t) {
    // REP 103 (x forward, y left, z up) to the library's base frame (x right, z forward, yaw about y down).
    twist_ = sim::BasePose{-t->linear.y, t->linear.x, -t->angular.z};
    if (!std::isfinite(twist_.x) || !std::isfinite(twist_.z) || !std::isfinite(twist_.yaw)) {
      ROS_ERROR("demoseg_sim_youbot: a non-finite cmd_vel: the base stops");
      twist_ = sim::BasePose{};
    }
    twist_at_ = ros::WallTime::now();
  }

  void onArm(const brics_actuator::JointPositions::ConstPtr& m) {
    robot::JointVector q = robot_->arm();
    int found = 0;
    for (const auto& v : m->positions) {
      for (int j = 0; j < robot::kArmJoints; ++j) {
        if (v.joint_uri != "arm_joint_" + std::to_string(j + 1)) continue;
        if (v.unit != "rad" || !std::isfinite(v.value)) {
          ROS_ERROR("demoseg_sim_youbot: arm command for %s in '%s' (%g) refused: the driver takes finite rad",
                    v.joint_uri.c_str(), v.unit.c_str(), v.value);
          return;
        }
        q[j] = v.value;
        ++found;
      }
    }
    if (found == 0) return;
    arm_target_ = clampToDriver(q);
  }

  void stepBase(const ros::WallTime& now, double dt) {
    const bool fresh = (now - twist_at_).toSec() <= cmd_timeout_s_;
    const bool commanded = fresh && (twist_.x != 0 || twist_.z != 0 || twist_.yaw != 0);
    if (commanded) {
      moving_ = true;
      const double yaw_mid = motion_.yaw + 0.5 * twist_.yaw * dt;
      // The base's x and z axes in the frame the motion started in.
      motion_.x += (std::cos(yaw_mid) * twist_.x + std::sin(yaw_mid) * twist_.z) * dt;
      motion_.z += (-std::sin(yaw_mid) * twist_.x + std::cos(yaw_mid) * twist_.z) * dt;
      motion_.yaw += twist_.yaw * dt;
    } else if (moving_) {
      // The stop: the whole motion is one move of the simulator, its error model applied at once.
      robot_->moveBase(motion_.x, motion_.z, motion_.yaw);
      motion_ = sim::BasePose{};
      moving_ = false;
    }
  }

  void stepArm(double dt) {
    if (!arm_target_) return;
    if (robot_->armStopped()) {
      if ((*arm_target_ - robot::parkPose()).cwiseAbs().maxCoeff() < 1e-6) {
        ROS_WARN("demoseg_sim_youbot: park commanded after the protective stop: the arm is back at park");
        robot_->recoverToPark();
      }
      return;
    }
    const auto step = robot_->moveArmToward(*arm_target_, arm_speed_ * dt);
    if (step.collision) ROS_WARN("demoseg_sim_youbot: arm collision (%s): protective stop", step.what.c_str());
  }

  // While the base moves the encoders report the motion so far times the run's scale error.
  Pose odometryNow() const {
    const double k = 1.0 + robot_->odometryScaleError();
    return robot_->odometryBase() * sim::BasePose{motion_.x * k, motion_.z * k, motion_.yaw * k}.toPose();
  }

  void publishOdom() {
    const Pose T = toRep103(odometryNow());
    nav_msgs::Odometry o;
    o.header.stamp = ros::Time::now();
    o.header.frame_id = odom_frame_;
    o.child_frame_id = base_frame_;
    o.pose.pose = poseMsg(T);
    o.twist.twist.linear.x = twist_.z;
    o.twist.twist.linear.y = -twist_.x;
    o.twist.twist.angular.z = -twist_.yaw;
    odom_pub_.publish(o);
    geometry_msgs::TransformStamped t;
    t.header = o.header;
    t.child_frame_id = base_frame_;
    t.transform = ros1::toTransform(T);
    tf_.sendTransform(t);
  }

  void publishJoints() {
    sensor_msgs::JointState js;
    js.header.stamp = ros::Time::now();
    for (int j = 0; j < robot::kArmJoints; ++j) {
      js.name.push_back("arm_joint_" + std::to_string(j + 1));
      js.position.push_back(robot_->arm()[j]);
    }
    joints_pub_.publish(js);
  }

  // The renderer draws the world without the robot: a cloud is only true while the base stands still and the
  // arm is parked (and commanded to stay there), as the loop's snapshots are taken.
  bool idle() const {
    const robot::JointVector park = robot::parkPose();
    return !moving_ && (robot_->arm() - park).norm() < 1e-9 &&
           (!arm_target_ || (*arm_target_ - park).cwiseAbs().maxCoeff() < 1e-6);
  }

  // In a thread of its own: a render takes from tens to hundreds of milliseconds (more with rubble on the
  // floor), longer than odometry may go silent (YoubotRos stops the base after 0.5 s).
  void startRender() {
    render_stamp_ = ros::Time::now();  // the moment of capture, before the render
    render_ = std::async(std::launch::async, [this] {
      const auto t0 = ros::WallTime::now();
      autonomy::Snapshot s = robot_->snapshot();
      render_ms_ = 1e3 * (ros::WallTime::now() - t0).toSec();
      return s;
    });
  }

  void publishCloud() {
    const autonomy::Snapshot s = render_.get();
    sensor_msgs::PointCloud2 c = ros1::depthCloud(s.depth, s.rgb, s.camera);
    c.header.stamp = render_stamp_;
    c.header.frame_id = camera_frame_;
    c.header.seq = ++clouds_;
    sensor_msgs::CameraInfo info = ros1::cameraInfo(s.camera);
    info.header = c.header;
    info_pub_.publish(info);
    cloud_pub_.publish(c);
  }

  void publishTruth() {
    const Pose B = robot_->trueBase();
    const autonomy::PushTruth l = robot_->lastPush();
    const Plane w = robot_->trueWallPlane();
    nlohmann::json j;
    j["stamp"] = ros::Time::now().toSec();
    j["last_push"] = {{"pushed", l.pushed}, {"fallen", l.fallen}, {"blocked", l.blocked}, {"walled_in", l.walled_in},
                      {"removed_area_m2", l.removed_area_m2}};
    j["true_progress"] = robot_->trueProgress();
    j["base"] = {B.translation().x(), B.translation().z(), std::atan2(B.linear()(0, 2), B.linear()(2, 2))};
    j["wall_plane"] = {w.coeffs[0], w.coeffs[1], w.coeffs[2], w.coeffs[3]};
    j["removable_bricks"] = robot_->removableBricks();
    j["demolished_bricks"] = robot_->demolishedBricks();
    j["collisions"] = robot_->collisions();
    j["walled_in_pushes"] = robot_->walledInPushes();
    j["pushes"] = robot_->pushTips().size();
    j["arm_stopped"] = robot_->armStopped();
    j["odometry_scale_error"] = robot_->odometryScaleError();
    j["clouds"] = clouds_;
    j["render_ms"] = render_ms_.load();
    std_msgs::String m;
    m.data = j.dump();
    truth_pub_.publish(m);
  }

  ros::NodeHandle nh_;
  std::unique_ptr<autonomy::SimRobot> robot_;
  double cloud_rate_hz_ = 10, odom_rate_hz_ = 50, joint_rate_hz_ = 100, arm_speed_ = 1.5, cmd_timeout_s_ = 0.5;
  std::string odom_frame_, base_frame_, camera_frame_;
  ros::Publisher odom_pub_, joints_pub_, cloud_pub_, info_pub_, truth_pub_;
  ros::Subscriber twist_sub_, arm_sub_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  // Library base axes (x right, z forward, yaw about y down): twist_ holds rates (m/s, rad/s), motion_ the
  // motion integrated since the last stop, in the frame the base had then.
  sim::BasePose twist_, motion_;
  ros::WallTime twist_at_;
  bool moving_ = false;
  std::optional<robot::JointVector> arm_target_;
  std::uint32_t clouds_ = 0;
  std::future<autonomy::Snapshot> render_;
  ros::Time render_stamp_;
  std::atomic<double> render_ms_{0};
};

}  // namespace
}  // namespace demoseg::youbot

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // its log reaches a file line by line (tests, roslaunch)
  ros::init(argc, argv, "demoseg_sim_youbot");
  ros::NodeHandle nh, pnh("~");
  try {
    demoseg::youbot::SimYoubotNode node(nh, pnh);
    node.run();
  } catch (const demoseg::ParameterError& e) {
    ROS_FATAL("demoseg_sim_youbot: %s", e.what());
    return 2;
  } catch (const std::exception& e) {
    ROS_FATAL("demoseg_sim_youbot: %s", e.what());
    return 1;
  }
  return 0;
}
