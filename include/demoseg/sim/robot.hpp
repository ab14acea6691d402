#pragma once
// The paper's KUKA youBot as the simulator needs it (Sect. 6.1): an omnidirectional base on the floor that
// relocates parallel to the wall in short sideways translations, a Kinect on a fixed mount, and wheel
// odometry whose error accumulates with the distance driven.
#include "demoseg/core/types.hpp"
#include "demoseg/sim/random.hpp"

namespace demoseg::sim {

/// Base pose on the floor (world y = 0): position x, z in metres and heading `yaw` (radians) about the world
/// +y axis (down); yaw 0 faces the wall (+z).
struct BasePose {
  double x = 0, z = 0, yaw = 0;
  Pose toPose() const;  ///< T_world_base; the base frame has the world's axis convention (y down)
};

struct RobotParams {
  Pose T_base_camera = Pose::Identity();  ///< fixed Kinect mount (calibrated: odometry uses the same one)
  double speed_mps = 0.05;                ///< sideways relocation speed, for timestamps
  double dwell_s = 6.0;                   ///< time at each stance (snapshot + arm pushes), seconds
  // Execution: what the base really does for a commanded sideways move dx.
  double slip_lateral_per_m = 0.01;       ///< std of forward/backward (z) slip per metre moved
  double yaw_slip_rad_per_sqrt_m = 0.005; ///< std of true heading change, rad per sqrt(metre moved)
  // Odometry: what the wheel encoders report. A per-run scale error (wheel radius, mecanum roller slip)
  // gives the systematic 1-3 % drift; per-move noise and the heading random walk add to it.
  double scale_error_min = 0.01, scale_error_max = 0.03;  ///< |scale error| drawn uniformly, random sign
  double odom_noise_per_m = 0.003;        ///< std of per-move translation noise, per metre moved
  double odom_yaw_walk_rad_per_sqrt_m = 0.008;  ///< std of heading error growth, rad per sqrt(metre moved)
  void validate() const;
};

/// One robot run: the true base pose, the odometry estimate (both start at the same true pose), the time.
/// All randomness comes from the Rng given at construction.
class Robot {
 public:
  Robot(const RobotParams& params, const BasePose& start, Rng rng, double start_time_s = 1.0);

  /// Sideways move of dx_m along the base's x axis (commanded), then one dwell.
  void drive(double dx_m);
  /// A general omnidirectional move, commanded in the base frame: translate by (dx_m sideways, dz_m forward),
  /// then turn by dyaw_rad. The same error model as drive(): slip of slip_lateral_per_m per metre across the
  /// motion and a heading slip growing with the distance (a turn counts as its wheels' arc, 0.3 m per rad);
  /// odometry scales the commanded motion by the run's scale error, adds per-move noise and a heading walk.
  void move(double dx_m, double dz_m, double dyaw_rad);
  /// Dwell without moving (static snapshots).
  void wait();

  const BasePose& truth() const { return truth_; }
  const BasePose& odometry() const { return odometry_; }
  Pose trueCamera() const { return truth_.toPose() * params_.T_base_camera; }
  Pose odometryCamera() const { return odometry_.toPose() * params_.T_base_camera; }
  double distanceDriven() const { return distance_m_; }
  double time() const { return time_s_; }
  double scaleError() const { return scale_error_; }
  const RobotParams& params() const { return params_; }

 private:
  RobotParams params_;
  Rng rng_;
  BasePose truth_, odometry_;
  double scale_error_ = 0;
  double distance_m_ = 0;
  double time_s_ = 0;
};

/// Camera mount that puts the Kinect `height_m` above the floor and `forward_m` ahead of the base centre,
/// pitched down to look at a point `target_height_m` above the floor on a wall `standoff_m` ahead of the camera.
Pose kinectMount(double height_m, double forward_m, double target_height_m, double standoff_m);

}  // namespace demoseg::sim
