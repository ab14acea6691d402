#pragma once
// Exact capsule geometry for the youBot and its surroundings (no FCL): the arm's links and the pusher as
// capsules, the base and the Kinect as boxes, obstacles as capsules (tubes), boxes and half-spaces (the wall's
// face, the floor). Distances are exact for segment-segment and segment-half-space pairs and exact to 1e-7 m
// for segment-box pairs (convex 1-D minimisation). Eigen only.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "demoseg/core/types.hpp"
#include "demoseg/robot/youbot.hpp"

namespace demoseg::robot {

struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

/// Oriented box: `pose` maps box coordinates (centred, axis-aligned) to the frame it lives in.
struct Box {
  Pose pose = Pose::Identity();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
};

double segmentSegmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                              const Eigen::Vector3d& q1);
double pointBoxDistance(const Eigen::Vector3d& p, const Box& box);
double segmentBoxDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Box& box);
/// Surface-to-surface distances (negative or zero when they overlap; for capsule-box 0 means touching or
/// overlapping).
double distance(const Capsule& c, const Capsule& d);
double distance(const Capsule& c, const Box& box);
/// Signed distance of the capsule's surface from `plane` on its positive side (negative: it crosses).
double distance(const Capsule& c, const Plane& plane);
/// A tube as the capsule around its axis (conservative: the caps add one radius at each end).
Capsule capsuleOf(const Cylinder& c);

/// The robot's collision bodies for one joint vector, base frame.
/// kTool is the pusher's rod, kBracket the offset tool's bracket (a sphere at the flange for a straight tool).
enum ArmBody { kLink2 = 0, kLink3, kLink4, kTool, kBracket, kArmBodies };
const char* armBodyName(int body);

struct RobotBodies {
  Box turret;                ///< arm_link_1's URDF cylinder (r 0.080, 0.102 long) as its bounding box
  Capsule arm[kArmBodies];   ///< the moving links and the tool
};

/// The arm's capsules (each encloses the URDF's collision box of its link; the tool is the pusher rod).
RobotBodies robotBodies(const YoubotModel& model, const JointVector& q);
RobotBodies robotBodies(const YoubotModel& model, const ArmFk& fk);
/// The base box and the Kinect box, base frame.
Box baseBox();
Box kinectBox(const YoubotParams& params);

/// What the arm must keep away from, in the base frame (transform world obstacles with T_base_world).
struct Environment {
  std::vector<Capsule> tubes;      ///< obstacles (tubes, designated primitives) as capsules
  std::vector<Box> boxes;          ///< box obstacles
  std::vector<Plane> wall_planes;  ///< free side = positive side (the wall's face; normal toward the robot)
  std::vector<Box> wall_boxes;     ///< solid wall parts (the tool tip may touch these and wall_planes only)
  std::vector<Plane> floor_planes; ///< free side = positive side
  /// World-frame environment expressed in the base frame.
  Environment transformed(const Pose& T_base_world) const;
};

struct Clearances {
  double obstacle_m = 0.02;  ///< tubes and boxes (the contact-point clearance of issue 7 item 4)
  double wall_m = 0.01;      ///< every body but the tool's contact end
  double floor_m = 0.01;
  double self_m = 0.005;     ///< arm vs base, Kinect and non-adjacent links
};

struct CollisionReport {
  bool free = true;
  double min_distance_m = 1e9;  ///< smallest surface distance minus its clearance over all checked pairs
  std::string what;             ///< first violating pair, e.g. "tool vs tube 2"
};

/// Collision checker for one environment. `contact_exempt_m` > 0 exempts the last metres of the tool (toward
/// its tip) from the wall checks, for the final approach and the push; tubes and boxes always see the full tool.
class CollisionChecker {
 public:
  CollisionChecker(const YoubotModel& model, Environment env, Clearances clearances = {});
  bool isFree(const JointVector& q, double contact_exempt_m = 0.0) const;
  /// Every pair, with the smallest margin and the first violation (slower than isFree, for reports).
  CollisionReport check(const JointVector& q, double contact_exempt_m = 0.0) const;
  const Environment& environment() const { return env_; }
  const Clearances& clearances() const { return clearances_; }
  const YoubotModel& model() const { return model_; }

 private:
  template <bool Report>
  bool run(const JointVector& q, double exempt, CollisionReport* rep) const;
  YoubotModel model_;
  Environment env_;
  Clearances clearances_;
  Box base_, kinect_;
};

}  // namespace demoseg::robot
