#include "demoseg/youbot/ros_robot.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include <nlohmann/json.hpp>
#include <ros/ros.h>
#include <tf2/exceptions.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "demoseg/core/error.hpp"
#include "demoseg/ros/depth_cloud.hpp"
#include "demoseg/ros/frame_processor.hpp"
#include "demoseg/sim/robot.hpp"

namespace demoseg::youbot {

namespace {
// Library axes in REP 103 axes: x_ros = z_lib, y_ros = -x_lib, z_ros = -y_lib.
Eigen::Matrix3d libToRos() {
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return R;
}
Pose rotation(const Eigen::Matrix3d& R) {
  Pose T = Pose::Identity();
  T.linear() = R;
  return T;
}

double seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Yaw of a library-frame pose about the vertical (y down): positive turns +z toward +x.
double yawOf(const Pose& T) { return std::atan2(T.linear()(0, 2), T.linear()(2, 2)); }

// Seconds and stamps as a person reads them ("10 s", not "10.000000 s").
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, std::abs(v) >= 1e6 ? "%.3f" : "%g", v);
  return b;
}

std::string jointsText(const robot::JointVector& q) {
  char b[128];
  std::snprintf(b, sizeof b, "(%.3f, %.3f, %.3f, %.3f, %.3f)", q[0], q[1], q[2], q[3], q[4]);
  return b;
}

}  // namespace

Pose fromRep103(const Pose& T_ros) {
  const Pose C = rotation(libToRos());
  return C.inverse() * T_ros * C;
}
Pose toRep103(const Pose& T_lib) {
  const Pose C = rotation(libToRos());
  return C * T_lib * C.inverse();
}
Pose mountFromRep103(const Pose& T_rosbase_camera) { return rotation(libToRos()).inverse() * T_rosbase_camera; }
Pose mountToRep103(const Pose& T_libbase_camera) { return rotation(libToRos()) * T_libbase_camera; }

void RosRobotParams::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw ParameterError(std::string("RosRobotParams::") + name + " must be > 0");
  };
  positive(wait_s, "wait_s");
  positive(snapshot_timeout_s, "snapshot_timeout_s");
  positive(max_linear_mps, "max_linear_mps");
  positive(max_angular_rps, "max_angular_rps");
  positive(min_linear_mps, "min_linear_mps");
  positive(min_angular_rps, "min_angular_rps");
  positive(gain_per_s, "gain_per_s");
  positive(tolerance_m, "tolerance_m");
  positive(tolerance_rad, "tolerance_rad");
  positive(control_rate_hz, "control_rate_hz");
  positive(arm_step_rad, "arm_step_rad");
  positive(arm_reached_rad, "arm_reached_rad");
  positive(arm_stall_s, "arm_stall_s");
  positive(arm_timeout_s, "arm_timeout_s");
  positive(arm_silence_s, "arm_silence_s");
  if (arm_stall_messages < 1) throw ParameterError("RosRobotParams::arm_stall_messages must be >= 1");
  if (!(settle_s >= 0)) throw ParameterError("RosRobotParams::settle_s must be >= 0");
  if (!(arm_blend_rad >= arm_reached_rad)) throw ParameterError("RosRobotParams::arm_blend_rad must be >= arm_reached_rad");
  if (min_linear_mps > max_linear_mps || min_angular_rps > max_angular_rps)
    throw ParameterError("RosRobotParams: a minimum speed above its maximum");
  for (const auto* t : {&cloud_topic, &camera_info_topic, &base_frame})
    if (t->empty()) throw ParameterError("RosRobotParams: topic and frame names must not be empty");
}

// ---- RosSimTruth -------------------------------------------------------------------------------------------

RosSimTruth::RosSimTruth(ros::NodeHandle nh, const std::string& topic) {
  sub_ = nh.subscribe(topic, 10, &RosSimTruth::onTruth, this);
}

RosSimTruth::State RosSimTruth::parse(const std::string& text) {
  State s;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    s.stamp = j.at("stamp").get<double>();
    const auto& l = j.at("last_push");
    s.last.pushed = l.at("pushed").get<int>();
    s.last.fallen = l.at("fallen").get<int>();
    s.last.blocked = l.at("blocked").get<int>();
    s.last.walled_in = l.at("walled_in").get<int>();
    s.last.removed_area_m2 = l.at("removed_area_m2").get<double>();
    s.true_progress = j.at("true_progress").get<double>();
    const auto b = j.at("base").get<std::vector<double>>();  // x, z, yaw (world, y down)
    if (b.size() != 3) throw DataError("sim truth: 'base' must hold x, z, yaw");
    s.base = sim::BasePose{b[0], b[1], b[2]}.toPose();
    const auto w = j.at("wall_plane").get<std::vector<double>>();
    if (w.size() != 4) throw DataError("sim truth: 'wall_plane' must hold a, b, c, d");
    s.wall = Plane(Eigen::Vector4d(w[0], w[1], w[2], w[3]));
    s.removable = j.at("removable_bricks").get<int>();
    s.demolished = j.at("demolished_bricks").get<int>();
    s.collisions = j.at("collisions").get<int>();
    s.walled_in_pushes = j.at("walled_in_pushes").get<int>();
  } catch (const nlohmann::json::exception& e) {
    throw DataError(std::string("sim truth message: ") + e.what());
  }
  return s;
}

void RosSimTruth::onTruth(const std_msgs::String::ConstPtr& m) {
  try {
    State s = parse(m->data);
    std::lock_guard<std::mutex> lock(mutex_);
    state_ = s;
  } catch (const Error& e) {
    ROS_ERROR("demolish: %s (ignored)", e.what());
    return;
  }
  cv_.notify_all();
}

bool RosSimTruth::waitNewerThan(double t, double timeout_s) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                      [&] { return state_ && state_->stamp >= t; });
}

RosSimTruth::State RosSimTruth::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_ ? *state_ : State{};
}

autonomy::PushTruth RosSimTruth::lastPush() const { return state().last; }
double RosSimTruth::trueProgress() const { return state().true_progress; }
Pose RosSimTruth::trueBase() const { return state().base; }
Plane RosSimTruth::trueWallPlane() const { return state().wall; }
int RosSimTruth::removableBricks() const { return state().removable; }
int RosSimTruth::demolishedBricks() const { return state().demolished; }
int RosSimTruth::collisions() const { return state().collisions; }
int RosSimTruth::walledInPushes() const { return state().walled_in_pushes; }

// ---- RosRobot ----------------------------------------------------------------------------------------------

RosRobot::RosRobot(ros::NodeHandle nh, RosRobotParams params, robot::YoubotParams youbot)
    : p_((params.validate(), std::move(params))), nh_(nh), driver_(nh, p_.driver) {
  tf_ = std::make_unique<tf2_ros::Buffer>();
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_, nh_);
  cloud_sub_ = nh_.subscribe(p_.cloud_topic, 1, &RosRobot::onCloud, this);
  info_sub_ = nh_.subscribe(p_.camera_info_topic, 1, &RosRobot::onInfo, this);
  const auto t0 = std::chrono::steady_clock::now();
  const auto waited = [&] { return seconds(t0, std::chrono::steady_clock::now()); };
  {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, std::chrono::duration<double>(p_.wait_s), [&] { return info_ && cloud_; });
    if (!info_ || !cloud_)
      throw DeviceError("demolish --ros: no " +
                        std::string(!info_ ? "CameraInfo on " + nh_.resolveName(p_.camera_info_topic)
                                           : "cloud on " + nh_.resolveName(p_.cloud_topic)) +
                        " in " + num(p_.wait_s) + " s: is the camera driver running?");
    camera_frame_ = cloud_->header.frame_id;
  }
  while (!driver_.odometryFresh() && waited() < p_.wait_s) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!driver_.odometryFresh())
    throw DeviceError("demolish --ros: no fresh odometry on " + nh_.resolveName(p_.driver.odom) + " in " +
                      num(p_.wait_s) + " s: is the youBot driver running?");
  geometry_msgs::TransformStamped mount;
  try {
    const double left = std::max(0.1, p_.wait_s - waited());
    mount = tf_->lookupTransform(p_.base_frame, camera_frame_, ros::Time(0), ros::Duration(left));
  } catch (const tf2::TransformException& e) {
    throw DeviceError("demolish --ros: no transform " + p_.base_frame + " -> " + camera_frame_ +
                      " (the camera's mount) on tf: " + e.what());
  }
  youbot.T_base_camera =
      mountFromRep103(ros1::toPose(mount.transform, "tf " + p_.base_frame + " -> " + camera_frame_));
  youbot.limits = driverJointLimits();
  model_ = std::make_unique<robot::YoubotModel>(youbot);
  ROS_INFO("demolish: robot ready: clouds on %s (frame %s), odometry on %s, camera mount from tf %s -> %s",
           nh_.resolveName(p_.cloud_topic).c_str(), camera_frame_.c_str(), nh_.resolveName(p_.driver.odom).c_str(),
           p_.base_frame.c_str(), camera_frame_.c_str());
}

RosRobot::~RosRobot() { driver_.stopBase(); }

void RosRobot::onCloud(const sensor_msgs::PointCloud2::ConstPtr& m) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    cloud_ = m;
  }
  cv_.notify_all();
}

void RosRobot::onInfo(const sensor_msgs::CameraInfo::ConstPtr& m) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    info_ = m;
  }
  cv_.notify_all();
}

const robot::YoubotModel& RosRobot::model() const { return *model_; }

RosRobot::Stats RosRobot::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

Pose RosRobot::odomBaseNow(const char* what) const {
  const auto o = driver_.odometry();
  if (!o || !driver_.odometryFresh())
    throw DeviceError(std::string("demolish --ros: ") + what + ": odometry on " + nh_.resolveName(p_.driver.odom) +
                      " is stale or absent (older than " + num(p_.driver.odom_timeout_s) + " s)");
  return fromRep103(ros1::toPose(o->pose.pose, "odometry on " + nh_.resolveName(p_.driver.odom)));
}

Pose RosRobot::odometryBase() const { return odomBaseNow("odometryBase"); }

autonomy::Snapshot RosRobot::snapshot() {
  const auto t0 = std::chrono::steady_clock::now();
  const ros::Time asked = ros::Time::now();
  sensor_msgs::PointCloud2::ConstPtr cloud;
  sensor_msgs::CameraInfo::ConstPtr info;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    // A cloud stamped before the call may show the arm or a base still moving.
    cv_.wait_for(lock, std::chrono::duration<double>(p_.snapshot_timeout_s),
                 [&] { return cloud_ && cloud_->header.stamp >= asked; });
    if (!cloud_ || cloud_->header.stamp < asked)
      throw DeviceError("demolish --ros: snapshot: no cloud on " + nh_.resolveName(p_.cloud_topic) + " stamped after " +
                        num(asked.toSec()) + " in " + num(p_.snapshot_timeout_s) + " s");
    cloud = cloud_;
    info = info_;
  }
  autonomy::Snapshot s;
  s.camera = ros1::cameraFromInfo(*info);
  s.depth = ros1::cloudDepth(*cloud, s.camera, &s.rgb);
  if (cloud->header.frame_id != camera_frame_)
    throw DeviceError("demolish --ros: snapshot: the cloud's frame changed from '" + camera_frame_ + "' to '" +
                      cloud->header.frame_id + "'");
  s.odometry_camera = odomBaseNow("snapshot") * model_->params().T_base_camera;
  s.time_s = cloud->header.stamp.toSec();
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.snapshots;
  stats_.snapshot_wait_s += seconds(t0, std::chrono::steady_clock::now());
  return s;
}

void RosRobot::driveTo(const Pose& target, bool turn) {
  const Pose start = odomBaseNow("moveBase");
  const Pose E0 = start.inverse() * target;
  const double dist = E0.translation().norm(), ang = std::abs(yawOf(E0));
  const double timeout = 5.0 + 3.0 * (dist / p_.max_linear_mps + ang / p_.max_angular_rps);
  const auto t0 = std::chrono::steady_clock::now();
  ros::WallRate rate(p_.control_rate_hz);
  const auto clampSpeed = [](double e, double gain, double lo, double hi) {
    return std::clamp(gain * std::abs(e), lo, hi);
  };
  for (;;) {
    if (!ros::ok()) {
      driver_.stopBase();
      throw DeviceError("demolish --ros: moveBase: ROS is shutting down (interrupted): base stopped");
    }
    const Pose E = odomBaseNow("moveBase").inverse() * target;  // the target in the base frame now
    const Eigen::Vector2d e(E.translation().x(), E.translation().z());
    const double eyaw = yawOf(E);
    const bool at = e.norm() < p_.tolerance_m && std::abs(eyaw) < p_.tolerance_rad;
    if (at) break;
    if (seconds(t0, std::chrono::steady_clock::now()) > timeout) {
      driver_.stopBase();
      char b[256];
      std::snprintf(b, sizeof b,
                    "demolish --ros: moveBase: the base did not reach its %s target in %.1f s (still %.1f mm and "
                    "%.2f deg off by odometry): base stopped",
                    turn ? "turn" : "translation", timeout, 1e3 * e.norm(), eyaw * 180.0 / M_PI);
      throw DeviceError(b);
    }
    // Library base frame: vx right, vz forward, w about y down. A translation holds the heading, a turn
    // holds the position.
    Eigen::Vector2d v = Eigen::Vector2d::Zero();
    if (e.norm() >= p_.tolerance_m) v = e.normalized() * clampSpeed(e.norm(), p_.gain_per_s, p_.min_linear_mps, p_.max_linear_mps);
    double w = 0;
    if (std::abs(eyaw) >= p_.tolerance_rad)
      w = std::copysign(clampSpeed(eyaw, p_.gain_per_s, p_.min_angular_rps, p_.max_angular_rps), eyaw);
    // REP 103: x forward, y left, z up.
    if (!driver_.setBaseVelocity(v.y(), -v.x(), -w))
      throw DeviceError("demolish --ros: moveBase: the base command was refused (odometry on " +
                        nh_.resolveName(p_.driver.odom) + " stale): base stopped");
    rate.sleep();
  }
  driver_.stopBase();
}

void RosRobot::moveBase(double dx_m, double dz_m, double dyaw_rad) {
  if (!std::isfinite(dx_m) || !std::isfinite(dz_m) || !std::isfinite(dyaw_rad))
    throw ParameterError("RosRobot::moveBase: non-finite motion command");
  const auto t0 = std::chrono::steady_clock::now();
  const Pose start = odomBaseNow("moveBase");
  Pose T1 = start;
  T1.translation() += start.linear() * Eigen::Vector3d(dx_m, 0, dz_m);
  Pose T2 = T1;
  T2.linear() = T1.linear() * Eigen::AngleAxisd(dyaw_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  // Translate, then turn, as the interface says; each phase is one motion of the base between stops.
  if (std::hypot(dx_m, dz_m) >= p_.tolerance_m) {
    driveTo(T1, false);
    std::this_thread::sleep_for(std::chrono::duration<double>(p_.settle_s));
  }
  if (std::abs(dyaw_rad) >= p_.tolerance_rad) {
    driveTo(T2, true);
    std::this_thread::sleep_for(std::chrono::duration<double>(p_.settle_s));
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.base_moves;
    stats_.base_s += seconds(t0, std::chrono::steady_clock::now());
  }
  motionDone();
}

void RosRobot::motionDone() {
  if (motion_done_) motion_done_(ros::Time::now().toSec());
}

bool RosRobot::streamArm(const std::vector<robot::JointVector>& states, std::string& where) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  for (std::size_t i = 0; i < states.size(); ++i) {
    const bool last = i + 1 == states.size();
    const robot::JointVector sent = driver_.commandArm(states[i]);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.arm_commands;
    }
    const double need = last ? p_.arm_reached_rad : p_.arm_blend_rad;
    auto moved_at = clock::now();
    std::size_t moved_msgs = driver_.jointStatesReceived(), heard = moved_msgs;
    auto heard_at = moved_at;
    std::optional<robot::JointVector> prev;
    for (;;) {
      const auto q = driver_.armJoints();
      const auto now = clock::now();
      if (q) {
        if ((*q - sent).cwiseAbs().maxCoeff() <= need) break;
        if (!prev || (*q - *prev).cwiseAbs().maxCoeff() > 1e-4) {
          prev = q;
          moved_at = now;
          moved_msgs = driver_.jointStatesReceived();
        }
      }
      // Blocked: the driver keeps reporting (a silent driver is not a blocked arm) and nothing moves.
      if (seconds(moved_at, now) > p_.arm_stall_s && driver_.jointStatesReceived() >= moved_msgs + p_.arm_stall_messages) {
        char b[320];
        std::snprintf(b, sizeof b,
                      "arm stopped short of command %zu of %zu: joint_states %s, commanded %s (max joint error %.3f "
                      "rad, no joint moving for %.2f s of joint_states)",
                      i + 1, states.size(), q ? jointsText(*q).c_str() : "(none)", jointsText(sent).c_str(),
                      q ? (*q - sent).cwiseAbs().maxCoeff() : -1.0, p_.arm_stall_s);
        where = b;
        return false;
      }
      if (!ros::ok()) throw DeviceError("demolish --ros: executeArm: ROS is shutting down (interrupted)");
      if (driver_.jointStatesReceived() != heard) {
        heard = driver_.jointStatesReceived();
        heard_at = now;
      } else if (seconds(heard_at, now) > p_.arm_silence_s) {
        throw DeviceError("demolish --ros: executeArm: no joint_states on " + nh_.resolveName(p_.driver.joint_states) +
                          " for " + num(p_.arm_silence_s) + " s (at command " + std::to_string(i + 1) +
                          " of " + std::to_string(states.size()) + "): is the youBot driver running?");
      }
      if (seconds(t0, now) > p_.arm_timeout_s)
        throw DeviceError("demolish --ros: executeArm: the arm motion took more than " +
                          num(p_.arm_timeout_s) + " s (at command " + std::to_string(i + 1) + " of " +
                          std::to_string(states.size()) + ")");
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  return true;
}

autonomy::ArmExecution RosRobot::executeArm(const std::vector<robot::JointVector>& path,
                                            const std::vector<robot::JointVector>& approach) {
  autonomy::ArmExecution ex;
  if (path.empty()) return ex;
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& q : path)
    if (!q.allFinite()) throw ParameterError("RosRobot::executeArm: a path waypoint is not finite");
  for (const auto& q : approach)
    if (!q.allFinite()) throw ParameterError("RosRobot::executeArm: an approach waypoint is not finite");
  // Out along the path, into the wall along the approach, out again and back along the path to park.
  // From where the arm is (joint_states), should that not be the path's start exactly.
  std::vector<robot::JointVector> way;
  if (const auto now = driver_.armJoints()) way.push_back(*now);
  const std::vector<robot::JointVector> trip = autonomy::armRoundTrip(path, approach);
  way.insert(way.end(), trip.begin(), trip.end());
  std::vector<robot::JointVector> states;
  for (std::size_t i = 1; i < way.size(); ++i) robot::interpolateJoints(way[i - 1], way[i], p_.arm_step_rad, states);
  std::string where;
  if (!streamArm(states, where)) {
    // Blocked: a position-controlled arm that stops short of its command has hit something.
    ex.completed = false;
    ex.collision = true;
    ex.what = where;
    ROS_ERROR("demolish: %s; commanding the arm back to park", where.c_str());
    std::string again;
    if (!streamArm({robot::parkPose()}, again))
      throw DeviceError("demolish --ros: executeArm: after a blocked motion the arm does not return to park: " + again);
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.blocked;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.arm_motions;
    stats_.arm_s += seconds(t0, std::chrono::steady_clock::now());
  }
  motionDone();
  return ex;
}

}  // namespace demoseg::youbot
