#pragma once
// The KUKA youBot of the paper (Sect. 6.1) as a kinematic and geometric model: the 5-DOF arm with the joint
// origins, axes and limits of the public youbot_description URDF, forward kinematics, closed-form inverse
// kinematics, a pusher tool, the base box and the Kinect mount. Eigen only (no PCL). docs/robot.md has the
// conventions, the zero pose and the IK derivation.
//
// Frames. "base" is the frame of sim::BasePose::toPose(): origin on the floor below the base centre, the
// world's axis convention (x right, y down, z forward = the direction the base faces). "base_link" is the
// URDF's frame (x forward, y left, z up), kBaseLinkHeight above the floor; T_base_baselink() maps between them.
// Every public function takes and returns base-frame quantities unless its name says urdf/base_link.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "demoseg/core/types.hpp"

namespace demoseg::robot {

constexpr int kArmJoints = 5;
using JointVector = Eigen::Matrix<double, kArmJoints, 1>;

/// Constants of youbot_description (github.com/youbot/youbot_description: robots/youbot.urdf.xacro,
/// urdf/youbot_arm/arm.urdf.xacro, urdf/youbot_arm/limits.urdf.xacro, urdf/youbot_base/base.urdf.xacro).
namespace urdf {
constexpr double kPi = 3.1415926535897931;
constexpr double deg(double d) { return d * kPi / 180.0; }
// arm_joint_0 (fixed): arm_link_0 at (0.143, 0, 0.046) on base_link.
constexpr double kArm0X = 0.143, kArm0Z = 0.046;
// arm_joint_1: origin (0.024, 0, 0.096) rpy (0, 0, 170 deg) in arm_link_0, axis (0, 0, -1), limits [0, 338 deg].
constexpr double kJ1X = 0.024, kJ1Z = 0.096, kJ1Yaw = deg(170);
// arm_joint_2: origin (0.033, 0, 0.019) rpy (0, -65 deg, 0) in arm_link_1, axis (0, 1, 0), limits [0, 155 deg].
constexpr double kJ2X = 0.033, kJ2Z = 0.019, kJ2Pitch = deg(-65);
// arm_joint_3: origin (0, 0, 0.155) rpy (0, 146 deg, 0) in arm_link_2, axis (0, 1, 0), limits [-297 deg, 0].
constexpr double kJ3Z = 0.155, kJ3Pitch = deg(146);
// arm_joint_4: origin (0, 0, 0.135) rpy (0, -102.5 deg, 0) in arm_link_3, axis (0, 1, 0), limits [0, 205 deg].
constexpr double kJ4Z = 0.135, kJ4Pitch = deg(-102.5);
// arm_joint_5: origin (-0.002, 0, 0.130) rpy (0, 0, 167.5 deg) in arm_link_4, axis (0, 0, -1), [0, 335 deg].
constexpr double kJ5X = -0.002, kJ5Z = 0.130, kJ5Yaw = deg(167.5);
// Base collision box (base.urdf.xacro base_size_*), centred on base_link.
constexpr double kBaseSizeX = 0.570, kBaseSizeY = 0.360, kBaseSizeZ = 0.100;
// base_link above the floor: caster_offset_z (-0.034) plus wheel_radius (0.05).
constexpr double kBaseLinkHeight = 0.084;
}  // namespace urdf

struct JointLimits {
  JointVector lower, upper;
  bool contains(const JointVector& q, double tol = 1e-9) const;
};
/// The URDF's hard limits (lower/upper of each <limit>).
JointLimits urdfJointLimits();

/// The pusher tool on arm_link_5 (in place of the gripper): a bracket from the flange (arm_link_5's origin)
/// along arm_link_5's +x to (offset_m, 0, 0), then a rod along +z to the tip at (offset_m, 0, length_m); the
/// tip is the contact point and the approach direction is arm_link_5's +z. At roll 0 the bracket lies in the
/// arm's plane and hangs down in a horizontal push, so the rod pushes offset_m below the wrist. Why offset:
/// the joint-2 limit keeps the wrist above about 0.10 m close in, so a straight rod pushes the bottom two
/// courses only tilted down, and a tilted rod meets the course above or a tube along the course above
/// (docs/robot.md). 0: a straight rod from the flange.
struct ToolParams {
  double length_m = 0.15;
  double radius_m = 0.012;
  double offset_m = 0.15;
};

/// Kinect mount in the base frame, with sim::kinectMount()'s construction: `height_m` above the floor,
/// `forward_m` ahead of the base centre, pitched down toward a point `target_height_m` above the floor
/// `standoff_m` ahead of the camera. The defaults give sim::MockupParams' mount (data/mockup30).
Pose kinectExtrinsic(double height_m = 0.33, double forward_m = 0.10, double target_height_m = 0.2025,
                     double standoff_m = 0.85);

/// The Kinect's tilt motor turning its bar by `tilt_rad` (up positive) about a horizontal axis `pivot_below_m`
/// under the optical centre: the camera's motion in its own optical frame (x right, y down). The camera's
/// extrinsic at that tilt is T_base_camera * kinectTiltMotion(tilt, pivot).
Pose kinectTiltMotion(double tilt_rad, double pivot_below_m);

struct YoubotParams {
  ToolParams tool;
  JointLimits limits = urdfJointLimits();
  Pose T_base_camera = kinectExtrinsic();  ///< equals sim::RobotParams::T_base_camera of the mock-up
  // Collision model (capsules enclosing the URDF's collision boxes; see docs/robot.md).
  Eigen::Vector3d kinect_size_m{0.28, 0.07, 0.08};  ///< Kinect body box in the camera frame (x, y, z)
  double kinect_back_m = 0.03;                       ///< body centre behind the optical centre (camera -z)
  /// The tilt motor's axis under the optical centre (the motor sits in the Kinect's foot). The collision
  /// model keeps the body at tilt 0: a tilt of at most 27 deg moves it by under 2 cm.
  double kinect_tilt_pivot_m = 0.03;
  void validate() const;  ///< throws ParameterError
};

/// Joint positions in the URDF/youBot-driver convention: each joint is 0 at one mechanical stop. The zero pose
/// (all 0) is the folded rest pose. Planar angles of the arm (docs/robot.md):
///   heading  psi = 170 deg - q1      (about the up axis; 0 = arm plane along the base's forward axis)
///   alpha2       = q2 - 65 deg       (lower arm's tilt from vertical toward the arm's forward radial)
///   alpha3       = alpha2 + q3 + 146 deg
///   alpha4       = alpha3 + q4 - 102.5 deg   (the tool axis' tilt from vertical)
///   roll         = 167.5 deg - q5
JointVector candlePose();  ///< arm straight up, plane forward, roll 0: (170, 65, -146, 102.5, 167.5) deg
/// Parked out of the Kinect's view and clear of the base and the Kinect (snapshots, the planner's default
/// start): the arm turned to the left side, folded (docs/robot.md).
JointVector parkPose();
/// The states from `a` to `b` straight in joint space, at most `step` rad (L2) apart, `b` included exactly
/// and `a` not; appended to `out`.
void interpolateJoints(const JointVector& a, const JointVector& b, double step, std::vector<JointVector>& out);

struct ArmFk {
  /// T_base_link for arm_link_0 .. arm_link_5 (index 0 .. 5), base frame.
  Pose links[6];
  Pose tool;  ///< tool frame: arm_link_5 translated to the tip; its z axis is the approach direction
  Eigen::Vector3d tip() const { return tool.translation(); }
  Eigen::Vector3d approach() const { return tool.linear().col(2); }
};

struct IkSolution {
  JointVector q;
  bool forward = true;   ///< arm plane toward the target (false: reaching over backward, heading + 180 deg)
  bool elbow_up = true;  ///< elbow above the line from the shoulder (joint 2) to the wrist (joint 4)
};

/// Why an IK query has no solutions (the list says which of the 4 branches failed how).
struct IkResult {
  std::vector<IkSolution> solutions;  ///< within the joint limits, at most 4
  bool in_plane = true;       ///< false: the approach has a component across the arm's plane (|.| > 1e-6)
  int out_of_reach = 0;       ///< branches whose wrist is beyond the two links' reach
  int out_of_limits = 0;      ///< branches with a geometric solution outside the joint limits
};

class YoubotModel {
 public:
  explicit YoubotModel(const YoubotParams& params = {});
  const YoubotParams& params() const { return params_; }

  /// T_base_baselink: URDF base_link in the base frame.
  static Pose T_base_baselink();

  ArmFk forward(const JointVector& q) const;

  /// Joint 1's axis in the base frame: the vertical line x = 0, z = kJoint1Forward (the arm's plane contains it).
  static double joint1Forward();  ///< 0.167 m (arm_link_0 x + arm_joint_1 x)
  /// Closed-form IK for the tool tip at `tip` with the tool axis along `approach` (unit, base frame, pointing
  /// from the flange to the tip, i.e. into the wall for a push). The approach must lie in the arm's plane:
  /// the vertical plane through joint 1's axis that passes tool.offset_m x sin(roll) beside the tip (the
  /// bracket turns out of the plane with the roll), which at roll 0 is the plane through the tip that
  /// projectApproach() projects on. Joint 5 is set from `roll`. Up to 4 solutions (forward/backward x elbow
  /// up/down) within the limits.
  IkResult inverse(const Eigen::Vector3d& tip, const Eigen::Vector3d& approach, double roll = 0.0) const;

  /// The direction closest to `desired` that lies in the arm's plane through `tip` (unit; zero if `desired`
  /// is perpendicular to that plane); `deviation_rad` (optional) gets the angle between the two.
  static Eigen::Vector3d projectApproach(const Eigen::Vector3d& tip, const Eigen::Vector3d& desired,
                                         double* deviation_rad = nullptr);
  /// The same for the arm's plane at joint-5 `roll`, which passes tool.offset_m x sin(roll) beside the tip on
  /// the forward branch (the backward one's plane lies the other way; inverse() filters it). Equal to
  /// projectApproach() at roll 0. With the bracket turned up (roll near +-pi) the rod pushes above the wrist,
  /// which is what reaches the top of a wall horizontally (docs/robot.md "Reach").
  Eigen::Vector3d projectApproach(const Eigen::Vector3d& tip, const Eigen::Vector3d& desired, double roll,
                                  double* deviation_rad) const;

 private:
  YoubotParams params_;
};

/// Planar angles (heading, alpha2, alpha3, alpha4, roll) of a joint vector, per the table above.
JointVector planarAngles(const JointVector& q);

}  // namespace demoseg::robot
