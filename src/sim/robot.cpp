#include "demoseg/sim/robot.hpp"

#include <cmath>
#include <string>

#include "demoseg/core/error.hpp"

namespace demoseg::sim {

Pose BasePose::toPose() const {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, 0.0, z);
  return T;
}

void RobotParams::validate() const {
  const auto fail = [](const std::string& why) { throw ParameterError("sim::RobotParams: " + why); };
  if (!(speed_mps > 0)) fail("speed_mps must be > 0");
  if (!(dwell_s >= 0)) fail("dwell_s must be >= 0");
  if (!(scale_error_min >= 0 && scale_error_max >= scale_error_min)) fail("need 0 <= scale_error_min <= max");
  if (!(slip_lateral_per_m >= 0 && yaw_slip_rad_per_sqrt_m >= 0 && odom_noise_per_m >= 0 &&
        odom_yaw_walk_rad_per_sqrt_m >= 0)) {
    fail("noise levels must be >= 0");
  }
}

Robot::Robot(const RobotParams& params, const BasePose& start, Rng rng, double start_time_s)
    : params_(params), rng_(rng), truth_(start), odometry_(start), time_s_(start_time_s) {
  params_.validate();
  scale_error_ = rng_.uniform(params_.scale_error_min, params_.scale_error_max) * (rng_.bernoulli(0.5) ? 1 : -1);
}

namespace {
// Composes a base-frame increment (dx sideways, dz forward, dyaw) onto a pose.
void compose(BasePose& p, double dx, double dz, double dyaw) {
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  // R_y(yaw) * (dx, 0, dz): with y down, positive yaw turns +z toward +x.
  p.x += c * dx + s * dz;
  p.z += -s * dx + c * dz;
  p.yaw += dyaw;
}
}  // namespace

void Robot::drive(double dx_m) {
  const double d = std::abs(dx_m);
  // Every draw is made whatever the parameters, so a parameter set to 0 does not shift the stream.
  const double n_slip = rng_.normal(), n_yaw = rng_.normal();
  const double n_ox = rng_.normal(), n_oz = rng_.normal(), n_oyaw = rng_.normal();
  // Truth: the commanded sideways move, plus slip forward/back and a small heading change.
  const double dz_true = params_.slip_lateral_per_m * d * n_slip;
  const double dyaw_true = params_.yaw_slip_rad_per_sqrt_m * std::sqrt(d) * n_yaw;
  compose(truth_, dx_m, dz_true, dyaw_true);
  // Odometry: the encoders see the sideways move scaled by the run's scale error, miss the slip, and
  // integrate a heading error that grows as a random walk in the distance driven.
  const double dx_odo = dx_m * (1.0 + scale_error_) + params_.odom_noise_per_m * d * n_ox;
  const double dz_odo = params_.odom_noise_per_m * d * n_oz;
  const double dyaw_odo = dyaw_true + params_.odom_yaw_walk_rad_per_sqrt_m * std::sqrt(d) * n_oyaw;
  compose(odometry_, dx_odo, dz_odo, dyaw_odo);
  distance_m_ += d;
  time_s_ += d / params_.speed_mps + params_.dwell_s;
}

void Robot::move(double dx_m, double dz_m, double dyaw_rad) {
  // The wheels' path: translation plus the arc they roll to turn the base (half the youBot's diagonal
  // wheel base, 0.3 m, per radian).
  constexpr double kTurnArm_m = 0.3;
  const double d = std::hypot(dx_m, dz_m) + kTurnArm_m * std::abs(dyaw_rad);
  const double n_slip = rng_.normal(), n_yaw = rng_.normal();
  const double n_ox = rng_.normal(), n_oz = rng_.normal(), n_oyaw = rng_.normal();
  // Slip pushes the base across its direction of travel (for a pure turn: along z, as a sideways drive does).
  const double len = std::hypot(dx_m, dz_m);
  const double ux = len > 0 ? -dz_m / len : 0.0, uz = len > 0 ? dx_m / len : 1.0;
  const double slip = params_.slip_lateral_per_m * d * n_slip;
  const double dyaw_true = dyaw_rad + params_.yaw_slip_rad_per_sqrt_m * std::sqrt(d) * n_yaw;
  compose(truth_, dx_m + slip * ux, dz_m + slip * uz, 0.0);
  truth_.yaw += dyaw_true;
  const double k = 1.0 + scale_error_;
  compose(odometry_, dx_m * k + params_.odom_noise_per_m * d * n_ox, dz_m * k + params_.odom_noise_per_m * d * n_oz, 0.0);
  odometry_.yaw += dyaw_rad * k + (dyaw_true - dyaw_rad) + params_.odom_yaw_walk_rad_per_sqrt_m * std::sqrt(d) * n_oyaw;
  distance_m_ += d;
  time_s_ += d / params_.speed_mps;
}

void Robot::wait() { time_s_ += params_.dwell_s; }

Pose kinectMount(double height_m, double forward_m, double target_height_m, double standoff_m) {
  if (!(standoff_m > 0)) throw ParameterError("sim::kinectMount: standoff_m must be > 0");
  // Pitching down tilts the optical axis (+z) toward +y (down): a rotation of -pitch about the camera x axis.
  const double pitch = std::atan2(height_m - target_height_m, standoff_m);
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.0, -height_m, forward_m);
  return T;
}

}  // namespace demoseg::sim
