#pragma once
// The autonomy's RobotInterface over ROS 1 (issue 10, item 3; docs/ros.md): `demoseg demolish --ros` runs the
// closed loop of demoseg::autonomy on whatever speaks the youBot driver's topics (YoubotRos) and publishes an
// organized camera cloud: the real youBot with a Kinect driver, or demoseg_sim_youbot (the simulator as a
// fake driver and camera).
//
//   snapshot()     the first cloud stamped after the call (the base stands still, the arm is parked), its
//                  CameraInfo, and the odometry then times the camera's mount from tf (base_footprint to the
//                  cloud's frame);
//   moveBase()     closed on odometry: a translation, then a turn, each a proportional controller on odom's
//                  error, at most max_linear_mps / max_angular_rps, until within the tolerances;
//   executeArm()   the path, the approach, the approach back and the path back, densified to
//                  arm_step_rad and streamed as position commands, each sent when joint_states reach the
//                  previous one; an arm that stops short of a command (joint_states no longer move) was
//                  blocked: a collision, and the arm is commanded back to park.
//
// Frames: ROS uses REP 103 (base x forward, y left, z up; odom z up); the library's base and odometry frames
// have the camera's convention (x right, y down, z forward). fromRep103()/toRep103() convert.
// Any failure (no cloud, no transform, stale odometry, a base that does not get there, an arm that never
// moves) throws demoseg::Error naming the topic and the wait: the loop then stops with that message, and the
// base is stopped.
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <ros/node_handle.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/String.h>

#include "demoseg/autonomy/demolition.hpp"
#include "demoseg/youbot/youbot_ros.hpp"

namespace tf2_ros {
class Buffer;
class TransformListener;
}

namespace demoseg::youbot {

/// A pose between REP 103 frames (x forward, y left, z up) as the same pose between the library's frames
/// (x right, y down, z forward), and back.
Pose fromRep103(const Pose& T_ros);
Pose toRep103(const Pose& T_lib);
/// A camera mount (base to an optical frame, whose axes are the same in both conventions): only the base
/// side changes.
Pose mountFromRep103(const Pose& T_rosbase_camera);
Pose mountToRep103(const Pose& T_libbase_camera);

struct RosRobotParams {
  YoubotRosParams driver;
  std::string cloud_topic = "camera/depth_registered/points";
  std::string camera_info_topic = "camera/depth_registered/camera_info";
  std::string base_frame = "base_footprint";  ///< odom's child frame; the camera's mount is looked up from it
  double wait_s = 10.0;                       ///< for the first cloud, CameraInfo, odometry and the mount
  double snapshot_timeout_s = 5.0;
  // Base.
  double max_linear_mps = 0.2, max_angular_rps = 0.6;
  double min_linear_mps = 0.004, min_angular_rps = 0.01;  ///< so that the last millimetres do not crawl
  double gain_per_s = 2.0;
  double tolerance_m = 0.0005, tolerance_rad = 0.0005;
  double control_rate_hz = 50;
  double settle_s = 0.15;  ///< after the stop, before odometry is read
  // Arm.
  double arm_step_rad = 0.05;     ///< command spacing along the joint-space path (L2)
  double arm_reached_rad = 0.004; ///< joint_states within this (max joint) of a command: reached
  double arm_blend_rad = 0.03;    ///< the next command goes out once joint_states are within this of the last
  double arm_stall_s = 0.4;       ///< no joint moving by 1e-4 rad for this long, short of the command: blocked
  std::size_t arm_stall_messages = 10;  ///< ... over at least this many joint_states (a stalled driver is not a stop)
  double arm_timeout_s = 60.0;    ///< one arm motion
  double arm_silence_s = 1.0;     ///< no joint_states at all for this long: the driver is gone
  void validate() const;          ///< throws ParameterError
};

/// Ground truth a simulator publishes (demoseg_sim/truth, a JSON std_msgs/String), for the log only: the loop
/// never reads it to decide. Each message carries the simulator's time `stamp`; the robot waits for one newer
/// than the end of its last motion, so lastPush() and trueBase() belong to the step the loop is logging.
class RosSimTruth : public autonomy::GroundTruth {
 public:
  RosSimTruth(ros::NodeHandle nh, const std::string& topic = "demoseg_sim/truth");
  /// Waits (up to timeout_s) for a message stamped at or after `t`; false if none came.
  bool waitNewerThan(double t, double timeout_s) const;

  autonomy::PushTruth lastPush() const override;
  double trueProgress() const override;
  Pose trueBase() const override;
  Plane trueWallPlane() const override;
  int removableBricks() const override;
  int demolishedBricks() const override;
  int collisions() const override;
  int walledInPushes() const override;

  /// The message's fields, parsed (a simulator publishing a malformed one is logged and ignored).
  struct State {
    double stamp = -1;
    autonomy::PushTruth last;
    double true_progress = 0;
    Pose base = Pose::Identity();
    Plane wall;
    int removable = 0, demolished = 0, collisions = 0, walled_in_pushes = 0;
  };
  State state() const;
  /// Parses one message (throws DataError naming the field).
  static State parse(const std::string& json);

 private:
  void onTruth(const std_msgs::String::ConstPtr& m);
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::optional<State> state_;
  ros::Subscriber sub_;  // last: destroyed (unsubscribed) first, before what its callback touches
};

class RosRobot : public autonomy::RobotInterface {
 public:
  /// Waits for the camera's CameraInfo, odometry and the mount (throws Error after params.wait_s). The model is
  /// `youbot` with its T_base_camera replaced by the mount from tf and its joint limits by the driver's, so the
  /// planner never plans what the driver would clamp.
  RosRobot(ros::NodeHandle nh, RosRobotParams params = {}, robot::YoubotParams youbot = {});
  ~RosRobot() override;

  /// Called after every motion with its end time (ROS time, s): a RosSimTruth waits for its simulator there.
  void onMotionDone(std::function<void(double)> f) { motion_done_ = std::move(f); }

  const robot::YoubotModel& model() const override;
  autonomy::Snapshot snapshot() override;
  Pose odometryBase() const override;
  void moveBase(double dx_m, double dz_m, double dyaw_rad) override;
  autonomy::ArmExecution executeArm(const std::vector<robot::JointVector>& path,
                                    const std::vector<robot::JointVector>& approach) override;

  struct Stats {
    int snapshots = 0, base_moves = 0, arm_motions = 0, arm_commands = 0, blocked = 0;
    double base_s = 0, arm_s = 0, snapshot_wait_s = 0;
  };
  Stats stats() const;

 private:
  void onCloud(const sensor_msgs::PointCloud2::ConstPtr& m);
  void onInfo(const sensor_msgs::CameraInfo::ConstPtr& m);
  Pose odomBaseNow(const char* what) const;
  void driveTo(const Pose& target, bool turn);
  /// Streams `states` (already densified); false and `where` if the arm stopped short.
  bool streamArm(const std::vector<robot::JointVector>& states, std::string& where);
  void motionDone();

  RosRobotParams p_;
  ros::NodeHandle nh_;
  std::unique_ptr<robot::YoubotModel> model_;
  std::string camera_frame_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  sensor_msgs::PointCloud2::ConstPtr cloud_;
  sensor_msgs::CameraInfo::ConstPtr info_;
  std::function<void(double)> motion_done_;
  Stats stats_;
  // Last, so destroyed first: no callback may run into members already gone (roscpp's spinner threads
  // outlive this object's members otherwise).
  std::unique_ptr<tf2_ros::Buffer> tf_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  YoubotRos driver_;
  ros::Subscriber cloud_sub_, info_sub_;
};

}  // namespace demoseg::youbot
