#include "demoseg/planning/arm_planner.hpp"

#include <chrono>
#include <cmath>
#include <ctime>
#include <mutex>

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateProjections.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "demoseg/core/error.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace demoseg::planning {

using robot::JointVector;

const char* statusName(PlanStatus s) {
  switch (s) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kInvalidStart:
      return "invalid_start";
    case PlanStatus::kUnreachable:
      return "unreachable";
    case PlanStatus::kContactBlocked:
      return "contact_blocked";
    case PlanStatus::kNoPath:
      return "no_path";
  }
  return "?";
}

void ArmPlannerParams::validate() const {
  const auto fail = [](const std::string& why) { throw ParameterError("planning::ArmPlannerParams: " + why); };
  if (planner != "SBL" && planner != "RRTConnect") fail("planner '" + planner + "' is not one of SBL, RRTConnect");
  if (seed == 0) fail("seed must be > 0 (OMPL ignores 0)");
  if (max_iterations == 0) fail("max_iterations must be > 0");
  if (!(range_rad >= 0)) fail("range_rad must be >= 0");
  if (!(check_step_rad > 0 && check_step_rad < 0.5)) fail("check_step_rad must be in (0, 0.5)");
  if (!(approach_distance_m >= 0)) fail("approach_distance_m must be >= 0");
  if (!(approach_step_m > 0)) fail("approach_step_m must be > 0");
  if (!(push_depth_m >= 0)) fail("push_depth_m must be >= 0");
  if (!(contact_exempt_m >= 0)) fail("contact_exempt_m must be >= 0");
}

std::uint32_t seedOmpl(std::uint32_t seed) {
  static std::once_flag once;
  static std::uint32_t in_effect = 0;
  std::call_once(once, [seed] {
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(seed);
    in_effect = seed;
  });
  return in_effect;
}

namespace {
double ms(std::chrono::steady_clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }
double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * double(ts.tv_sec) + 1e-6 * double(ts.tv_nsec);
}

void toState(const JointVector& q, ob::State* s) {
  auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  for (int i = 0; i < robot::kArmJoints; ++i) v->values[i] = q[i];
}
JointVector fromState(const ob::State* s) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  JointVector q;
  for (int i = 0; i < robot::kArmJoints; ++i) q[i] = v->values[i];
  return q;
}
}  // namespace

ArmPlanner::ArmPlanner(const robot::CollisionChecker& checker, ArmPlannerParams params)
    : checker_(checker), params_(std::move(params)) {
  params_.validate();
  seedOmpl(params_.seed);
}

ArmPlanner::~ArmPlanner() = default;

bool ArmPlanner::motionValid(const JointVector& a, const JointVector& b) const {
  const double d = (b - a).norm();
  const int n = std::max(1, int(std::ceil(d / params_.check_step_rad)));
  for (int i = 1; i <= n; ++i) {
    if (!checker_.isFree(a + (b - a) * (double(i) / n))) return false;
  }
  return true;
}

std::vector<ArmPlanner::Goal> ArmPlanner::goals(const ArmQuery& query, int* ik_solutions, bool* in_plane) const {
  const robot::YoubotModel& m = checker_.model();
  const Eigen::Vector3d a = query.approach.normalized();
  const Eigen::Vector3d pre = query.contact - params_.approach_distance_m * a;
  const robot::IkResult ik = m.inverse(pre, a, query.roll_rad);
  if (ik_solutions) *ik_solutions = int(ik.solutions.size());
  if (in_plane) *in_plane = ik.in_plane;
  std::vector<Goal> out;
  const double E = params_.contact_exempt_m + params_.push_depth_m;
  const double s_end = -params_.push_depth_m;
  const double span = params_.approach_distance_m - s_end;
  const int steps = std::max(1, int(std::ceil(span / params_.approach_step_m)));
  for (const auto& sol : ik.solutions) {
    if (!checker_.isFree(sol.q)) continue;
    Goal g;
    g.ik = sol;
    g.approach.push_back(sol.q);
    bool ok = true;
    for (int k = 1; k <= steps && ok; ++k) {
      // s: how far the tip still is before the contact point along the approach.
      const double s = params_.approach_distance_m - span * (double(k) / steps);
      const robot::IkResult r = m.inverse(query.contact - s * a, a, query.roll_rad);
      const JointVector* next = nullptr;
      for (const auto& c : r.solutions) {
        if (c.forward == sol.forward && c.elbow_up == sol.elbow_up) next = &c.q;
      }
      // The same branch, continuous (a 2 mm tip step moves no joint by more than a few hundredths of a rad
      // away from singularities), and collision-free with the tool's end allowed on the wall near the contact.
      if (!next || (*next - g.approach.back()).cwiseAbs().maxCoeff() > 0.2) {
        ok = false;
        break;
      }
      const double exempt = std::max(0.0, E - s);
      if (!checker_.isFree(*next, exempt)) ok = false;
      g.approach.push_back(*next);
    }
    if (ok) out.push_back(std::move(g));
  }
  return out;
}

ArmPlan ArmPlanner::plan(const ArmQuery& query) const {
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = threadCpuMs();
  ArmPlan res;
  const robot::JointLimits& lim = checker_.model().params().limits;
  if (!lim.contains(query.start) || !checker_.isFree(query.start)) {
    res.status = PlanStatus::kInvalidStart;
    const auto rep = checker_.check(query.start);
    res.message = lim.contains(query.start) ? "start collides: " + rep.what : "start outside the joint limits";
    res.total_ms = ms(std::chrono::steady_clock::now() - t0);
    res.total_cpu_ms = threadCpuMs() - c0;
    return res;
  }
  bool in_plane = true;
  const std::vector<Goal> goals = this->goals(query, &res.ik_solutions, &in_plane);
  res.valid_goals = int(goals.size());
  if (goals.empty()) {
    res.status = res.ik_solutions == 0 ? PlanStatus::kUnreachable : PlanStatus::kContactBlocked;
    res.message = !in_plane               ? "approach not in the arm's plane"
                  : res.ik_solutions == 0 ? "no IK solution within the joint limits at the pre-contact pose"
                                          : "every IK solution collides at pre-contact or on its approach";
    res.total_ms = ms(std::chrono::steady_clock::now() - t0);
    res.total_cpu_ms = threadCpuMs() - c0;
    return res;
  }

  // The joint space: the URDF's limits, L2 metric; motion checks every check_step_rad.
  auto space = std::make_shared<ob::RealVectorStateSpace>(robot::kArmJoints);
  ob::RealVectorBounds bounds(robot::kArmJoints);
  for (int i = 0; i < robot::kArmJoints; ++i) {
    bounds.setLow(i, lim.lower[i]);
    bounds.setHigh(i, lim.upper[i]);
  }
  space->setBounds(bounds);
  // SBL's grid: joints 1-3 (heading, shoulder, elbow), which place the wrist.
  space->registerDefaultProjection(
      std::make_shared<ob::RealVectorOrthogonalProjectionEvaluator>(space, std::vector<unsigned int>{0, 1, 2}));
  auto si = std::make_shared<ob::SpaceInformation>(space);
  const robot::CollisionChecker* cc = &checker_;
  si->setStateValidityChecker([cc](const ob::State* s) { return cc->isFree(fromState(s)); });
  si->setStateValidityCheckingResolution(params_.check_step_rad / space->getMaximumExtent());
  si->setup();

  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  {
    ob::ScopedState<> start(space);
    toState(query.start, start.get());
    pdef->addStartState(start);
  }
  auto goal_states = std::make_shared<ob::GoalStates>(si);
  for (const auto& g : goals) {
    ob::ScopedState<> s(space);
    toState(g.ik.q, s.get());
    goal_states->addState(s);
  }
  pdef->setGoal(goal_states);

  ob::PlannerPtr planner;
  if (params_.planner == "SBL") {
    auto p = std::make_shared<og::SBL>(si);
    if (params_.range_rad > 0) p->setRange(params_.range_rad);
    planner = p;
  } else {
    auto p = std::make_shared<og::RRTConnect>(si);
    if (params_.range_rad > 0) p->setRange(params_.range_rad);
    planner = p;
  }
  planner->setProblemDefinition(pdef);
  planner->setup();

  std::size_t polls = 0;
  const std::size_t budget = params_.max_iterations;
  ob::PlannerTerminationCondition ptc([&polls, budget] { return ++polls > budget; });
  const auto t1 = std::chrono::steady_clock::now();
  const ob::PlannerStatus st = planner->solve(ptc);
  const auto t2 = std::chrono::steady_clock::now();
  res.plan_ms = ms(t2 - t1);
  res.iterations = std::min(polls, budget);
  if (st != ob::PlannerStatus::EXACT_SOLUTION || !pdef->getSolutionPath()) {
    res.status = PlanStatus::kNoPath;
    res.message = "no path within " + std::to_string(budget) + " iterations";
    res.total_ms = ms(std::chrono::steady_clock::now() - t0);
    res.total_cpu_ms = threadCpuMs() - c0;
    return res;
  }
  auto& path = *pdef->getSolutionPath()->as<og::PathGeometric>();
  res.raw_length_rad = path.length();
  if (params_.simplify) {
    og::PathSimplifier ps(si);
    ps.reduceVertices(path);
    ps.shortcutPath(path);
    ps.reduceVertices(path);
  }
  res.simplify_ms = ms(std::chrono::steady_clock::now() - t2);
  res.path_length_rad = path.length();
  for (std::size_t i = 0; i < path.getStateCount(); ++i) res.path.push_back(fromState(path.getState(i)));
  // Which goal was reached: the nearest goal to the path's end.
  std::size_t best = 0;
  double best_d = 1e9;
  for (std::size_t i = 0; i < goals.size(); ++i) {
    const double d = (goals[i].ik.q - res.path.back()).norm();
    if (d < best_d) best_d = d, best = i;
  }
  res.goal = goals[best].ik;
  res.approach = goals[best].approach;
  // Tool-tip distance along the joint path (sampled at the check step) and the approach.
  const robot::YoubotModel& m = checker_.model();
  Eigen::Vector3d prev = m.forward(res.path.front()).tip();
  for (std::size_t i = 1; i < res.path.size(); ++i) {
    const JointVector a = res.path[i - 1], b = res.path[i];
    const int n = std::max(1, int(std::ceil((b - a).norm() / params_.check_step_rad)));
    for (int k = 1; k <= n; ++k) {
      const Eigen::Vector3d t = m.forward(a + (b - a) * (double(k) / n)).tip();
      res.tip_path_length_m += (t - prev).norm();
      prev = t;
    }
  }
  res.tip_path_length_m += params_.approach_distance_m + params_.push_depth_m;
  res.status = PlanStatus::kOk;
  res.total_ms = ms(std::chrono::steady_clock::now() - t0);
  res.total_cpu_ms = threadCpuMs() - c0;
  return res;
}

}  // namespace demoseg::planning
