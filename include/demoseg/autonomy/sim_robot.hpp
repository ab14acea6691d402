#pragma once
// The simulator as the loop's robot (issue 7, item 2): the youBot's base moves with odometry error, the arm
// moves along joint paths and pushes, and every configuration it passes through is checked against the true
// world (the tubes, the floor, the bricks still standing) with no clearance: a touch anywhere but at the
// contact is a collision. Snapshots are rendered with the arm parked out of view.
#include <memory>
#include <string>

#include "demoseg/autonomy/demolition.hpp"
#include "demoseg/sim/designation.hpp"
#include "demoseg/sim/kinect.hpp"
#include "demoseg/sim/mockup.hpp"
#include "demoseg/sim/robot.hpp"

namespace demoseg::autonomy {

/// The tilt motor's range either way of a Kinect v1 (its foot turns the bar +-27 deg).
inline constexpr double kKinectV1TiltRangeDeg = 27.0;

struct SimRobotParams {
  sim::MockupParams wall;
  sim::KinectParams kinect;
  std::uint64_t seed = 1;
  // The start pose is drawn from the seed (item 6): distance from the wall's face to the base centre,
  // heading and sideways offset.
  double start_distance_min_m = 1.2, start_distance_max_m = 2.0;
  double start_yaw_max_deg = 20, start_lateral_max_m = 0.3;
  double arm_check_step_rad = 0.005;  ///< joint-space spacing of the executed path's collision checks
  // The Kinect v1's tilt motor (+-kKinectV1TiltRangeDeg): imprecise (where it stops is the command
  // plus a 1 deg sigma), its accelerometer read at rest to 0.1 deg (sigma, a few readings averaged). 0, the
  // default: a fixed mount, as data/mockup30 was taken with (`demoseg demolish` gives the robot its motor); the
  // tilt's reading noise alone moves a run's base estimates by a millimetre, and the loop's choices with them.
  double camera_tilt_max_deg = 0.0;
  double camera_tilt_error_deg = 1.0;
  double camera_tilt_reading_deg = 0.1;
  robot::YoubotParams youbot;         ///< its T_base_camera is replaced by the wall scenario's mount
};

/// The scenario `demoseg demolish` and demoseg_sim_youbot build from their options: the mock-up (width and
/// height 0), or a wall of `width_m` x `height_m` in bricks of `brick` (W, H, D; the mock-up's when null);
/// `tubes` laid out from the seed (-1: the mock-up's 4 fixed tubes), `walled_in` hidden tubes. Throws
/// ParameterError naming the option.
SimRobotParams simWall(std::uint64_t seed, double width_m, double height_m, int tubes, int walled_in,
                       const Eigen::Vector3d* brick = nullptr);

class SimRobot : public RobotInterface, public GroundTruth {
 public:
  explicit SimRobot(const SimRobotParams& params);
  ~SimRobot() override;

  const robot::YoubotModel& model() const override;
  Snapshot snapshot() override;
  Pose odometryBase() const override;
  void moveBase(double dx_m, double dz_m, double dyaw_rad) override;
  double maxCameraTilt() const override;
  void tiltCamera(double tilt_rad) override;
  double trueCameraTilt() const;  ///< where the motor stopped (rad)
  ArmExecution executeArm(const std::vector<robot::JointVector>& path,
                          const std::vector<robot::JointVector>& approach) override;

  PushTruth lastPush() const override;
  double trueProgress() const override;
  Pose trueBase() const override;
  Plane trueWallPlane() const override;
  int removableBricks() const override;
  std::vector<std::pair<int, double>> standingRemovable() const override;
  int demolishedBricks() const override;
  int collisions() const override;
  int walledInPushes() const override;

  /// The supervisor's designation episode (issue 8) as the robot's camera sees it now, from where it stands:
  /// each walled-in tube of the wall (SimRobotParams::wall.walled_in_tubes) and a no-go region if asked. It
  /// reads the world as it is: use it while the robot stands still, before the next push.
  sim::DesignationEpisode designationEpisode(const sim::DesignationParams& params = {}, bool no_go_region = true) const;
  // The robot driven as a ROS driver drives it (issue 10, item 3: demoseg_sim_youbot, the fake youBot driver):
  // the base integrates velocity commands between stops, the arm follows position commands state by state.

  /// The odometry's scale error of this run: the encoders report the wheels' motion times 1 + this.
  double odometryScaleError() const;
  /// Where the arm is (parked at the start).
  const robot::JointVector& arm() const;
  struct ArmStep {
    bool collision = false;  ///< the arm touched something: it stays where it touched (a protective stop)
    std::string what;        ///< as ArmExecution::what
    bool pushed = false;     ///< a stroke into the face ended here and pushed (lastPush() has its outcome)
  };
  /// Moves the arm straight in joint space from arm() toward `q`, by at most `max_rad` (L2), checking every
  /// state (SimRobotParams::arm_check_step_rad apart) against the true world as executeArm does. A stroke is
  /// the tool's stay past the wall's face: the bricks under its tip are the contact (their touch is the push,
  /// not a collision), and the push happens at the deepest point, when the tool starts back. Leaving park
  /// starts a new arm motion (lastPush() is cleared). After a collision the arm refuses to move until
  /// recoverToPark().
  ArmStep moveArmToward(const robot::JointVector& q, double max_rad);
  bool armStopped() const;  ///< stopped by a collision, waiting for recoverToPark()
  /// The protective stop's recovery: the arm is put back at park (as executeArm assumes after a collision).
  void recoverToPark();

  /// Where each push's tip went (world frame, the deepest point), for ground-truth checks.
  const std::vector<Eigen::Vector3d>& pushTips() const;

  const sim::MockupScenario& world() const;
  const sim::BasePose& startPose() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace demoseg::autonomy
