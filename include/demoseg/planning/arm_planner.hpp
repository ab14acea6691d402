#pragma once
// Low-level planning (issue 7, item 5): collision-free arm motions in the youBot's joint space with OMPL's SBL
// (or RRTConnect, for comparison), ending in a Cartesian straight-line approach of the tool along its
// approach direction to the contact point, and path simplification. OMPL stays inside src/planning/.
//
// Deterministic: OMPL's global seed is set (seedOmpl) before the first OMPL object of the process exists, and
// the planners stop after a number of iterations, never on a clock. The same queries in the same order give the
// same plans in every run.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "demoseg/robot/collision.hpp"
#include "demoseg/robot/youbot.hpp"

namespace demoseg::planning {

struct ArmPlannerParams {
  std::string planner = "SBL";          ///< "SBL" or "RRTConnect"
  std::uint32_t seed = 1;               ///< OMPL's global seed (the first planner of a process sets it; > 0)
  std::size_t max_iterations = 20000;   ///< termination: planner iterations (termination-condition polls)
  double range_rad = 0.0;               ///< planner step; 0: OMPL's default (0.2 x the space's extent)
  double check_step_rad = 0.005;        ///< motion checks every this much joint-space distance (L2)
  bool simplify = true;                 ///< reduceVertices + shortcutPath (OMPL PathSimplifier)
  double approach_distance_m = 0.05;    ///< pre-contact point this far back along the approach
  double approach_step_m = 0.002;       ///< Cartesian approach sampled at this tip spacing
  double push_depth_m = 0.0;            ///< the approach continues this far past the contact (the push)
  /// Length of the tool's end, measured back from the contact point, that may touch the wall (the contact
  /// itself); it must cover the wall clearance plus the tool radius at the approach's incidence.
  double contact_exempt_m = 0.03;
  void validate() const;                ///< throws ParameterError
};

/// One query, base frame. `approach` (unit) must lie in the arm's plane at `roll_rad` through `contact`
/// (robot::YoubotModel::projectApproach with the roll).
struct ArmQuery {
  robot::JointVector start = robot::parkPose();
  Eigen::Vector3d contact = Eigen::Vector3d::Zero();
  Eigen::Vector3d approach = Eigen::Vector3d::UnitZ();
  /// Joint 5's roll of the offset pusher (robot::YoubotModel::inverse): 0 hangs the rod below the wrist,
  /// near +-pi puts it above (the top of a tall wall).
  double roll_rad = 0.0;
};

enum class PlanStatus {
  kOk,
  kInvalidStart,     ///< the start configuration collides or is outside the limits
  kUnreachable,      ///< no IK solution for the pre-contact pose or the approach (or approach out of plane)
  kContactBlocked,   ///< IK solutions exist but each collides at pre-contact or somewhere on its approach
  kNoPath,           ///< the planner used its iteration budget without a path
};
const char* statusName(PlanStatus s);

struct ArmPlan {
  PlanStatus status = PlanStatus::kNoPath;
  std::vector<robot::JointVector> path;      ///< start .. pre-contact, the planner's (simplified) waypoints
  std::vector<robot::JointVector> approach;  ///< pre-contact .. contact (+ push), every approach_step_m
  robot::IkSolution goal;                    ///< the branch reached (valid when status == kOk)
  int ik_solutions = 0;                      ///< IK solutions at the pre-contact pose (within limits)
  int valid_goals = 0;                       ///< of which collision-free, with a collision-free approach
  std::size_t iterations = 0;                ///< planner iterations used
  double plan_ms = 0;                        ///< planner solve() (measured, not used for termination)
  double simplify_ms = 0;
  double total_ms = 0;                       ///< the whole plan() call, goals and approach included (wall clock)
  double total_cpu_ms = 0;                   ///< ... as this thread's CPU time (one core, whatever the load)
  double path_length_rad = 0;                ///< joint-space length of `path` (after simplification)
  double raw_length_rad = 0;                 ///< ... before simplification
  double tip_path_length_m = 0;              ///< tool-tip distance travelled along `path`
  std::string message;
  bool ok() const { return status == PlanStatus::kOk; }
};

/// Sets OMPL's global seed and its log level (warnings only). Only the first call has an effect (later seeds
/// would not make OMPL deterministic, see docs/robot.md); returns the seed in effect.
std::uint32_t seedOmpl(std::uint32_t seed);

class ArmPlanner {
 public:
  ArmPlanner(const robot::CollisionChecker& checker, ArmPlannerParams params = {});
  ~ArmPlanner();
  ArmPlanner(const ArmPlanner&) = delete;
  ArmPlanner& operator=(const ArmPlanner&) = delete;

  ArmPlan plan(const ArmQuery& query) const;

  /// Collision-free IK solutions at the pre-contact pose whose whole Cartesian approach is collision-free
  /// (the goals the planner may reach), with the approaches. Used to validate contact points (item 4).
  struct Goal {
    robot::IkSolution ik;
    std::vector<robot::JointVector> approach;
  };
  std::vector<Goal> goals(const ArmQuery& query, int* ik_solutions = nullptr, bool* in_plane = nullptr) const;

  /// The straight joint-space segment a-b, checked every check_step_rad.
  bool motionValid(const robot::JointVector& a, const robot::JointVector& b) const;

  const robot::CollisionChecker& checker() const { return checker_; }
  const ArmPlannerParams& params() const { return params_; }

 private:
  const robot::CollisionChecker& checker_;
  ArmPlannerParams params_;
};

}  // namespace demoseg::planning
