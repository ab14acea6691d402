#include "demoseg/autonomy/sim_robot.hpp"

#include <algorithm>
#include <cmath>

#include "demoseg/core/error.hpp"
#include "demoseg/robot/collision.hpp"

namespace demoseg::autonomy {

namespace {
constexpr double kPi = 3.14159265358979323846;

// Joint-space states from a to b, every `step` rad (L2), b included.
void interpolate(const robot::JointVector& a, const robot::JointVector& b, double step,
                 std::vector<robot::JointVector>& out) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
  for (int i = 1; i <= n; ++i) out.push_back(a + (b - a) * (double(i) / n));
}

robot::Box brickBox(const sim::Brick& b) {
  robot::Box box;
  box.pose = Pose::Identity();
  box.pose.translation() = b.centre();
  box.half = 0.5 * (b.max - b.min);
  return box;
}
}  // namespace

struct SimRobot::Impl {
  SimRobotParams params;
  sim::MockupScenario world;
  robot::YoubotModel model;
  sim::BasePose start;
  std::unique_ptr<sim::Robot> base;
  int snapshots = 0, pushes = 0, collisions = 0, walled_in_pushes = 0;
  std::vector<Eigen::Vector3d> tips;  // world, the deepest point of every push
  PushTruth last;
  double removed_area_m2 = 0;

  explicit Impl(const SimRobotParams& p) : params(p), world(p.seed, p.wall), model(youbotFor(p, world)) {
    sim::Rng rng = sim::Rng::stream(p.seed, 0xA990);
    const double dist = rng.uniform(p.start_distance_min_m, p.start_distance_max_m);
    const double yaw = rng.uniform(-1.0, 1.0) * p.start_yaw_max_deg * kPi / 180.0;
    const double lateral = rng.uniform(-1.0, 1.0) * p.start_lateral_max_m;
    start = sim::BasePose{lateral, -dist, yaw};
    base = std::make_unique<sim::Robot>(world.robotParams(), start, sim::Rng::stream(p.seed, 0xA991), 0.0);
  }

  static robot::YoubotModel youbotFor(const SimRobotParams& p, const sim::MockupScenario& w) {
    robot::YoubotParams yp = p.youbot;
    yp.T_base_camera = w.robotParams().T_base_camera;
    return robot::YoubotModel(yp);
  }

  // The true world around the arm, base frame: tubes, the floor, and the standing bricks split into those the
  // push may touch (`contact`, the tool's end exempted) and the rest.
  robot::Environment trueEnvironment(const std::vector<int>& exclude) const {
    robot::Environment env;
    env.floor_planes.push_back(Plane(Eigen::Vector3d(0, -1, 0), 0.0));
    for (const sim::Tube& t : world.tubes()) env.tubes.push_back(robot::capsuleOf(t.cylinder));
    for (const sim::Brick* b : world.presentBricks()) {
      if (std::find(exclude.begin(), exclude.end(), b->id) == exclude.end()) env.wall_boxes.push_back(brickBox(*b));
    }
    return env.transformed(base->truth().toPose().inverse());
  }
};

SimRobot::SimRobot(const SimRobotParams& params) : impl_(std::make_unique<Impl>(params)) { params.kinect.validate(); }
SimRobot::~SimRobot() = default;

const robot::YoubotModel& SimRobot::model() const { return impl_->model; }

Snapshot SimRobot::snapshot() {
  Impl& s = *impl_;
  s.base->wait();
  sim::Rng rng = sim::Rng::stream(s.params.seed, 0x5A4E, static_cast<std::uint64_t>(s.snapshots++));
  sim::RenderedFrame f = sim::renderKinect(s.world.scene(), s.base->trueCamera(), s.params.kinect, rng);
  Snapshot out;
  out.depth = std::move(f.depth);
  out.rgb = std::move(f.rgb);
  out.camera = s.params.kinect.camera;
  out.odometry_camera = s.base->odometryCamera();
  out.time_s = s.base->time();
  return out;
}

Pose SimRobot::odometryBase() const { return impl_->base->odometry().toPose(); }

void SimRobot::moveBase(double dx_m, double dz_m, double dyaw_rad) {
  if (!std::isfinite(dx_m) || !std::isfinite(dz_m) || !std::isfinite(dyaw_rad)) {
    throw ParameterError("SimRobot::moveBase: non-finite motion command");
  }
  impl_->base->move(dx_m, dz_m, dyaw_rad);
}

ArmExecution SimRobot::executeArm(const std::vector<robot::JointVector>& path,
                                  const std::vector<robot::JointVector>& approach) {
  Impl& s = *impl_;
  ArmExecution ex;
  s.last = PushTruth{};
  if (path.empty()) return ex;
  const double step = s.params.arm_check_step_rad;
  robot::Clearances touch;  // no margins: the truth is contact
  touch.obstacle_m = touch.wall_m = touch.floor_m = touch.self_m = 0.0;
  // Where the push ends, and which bricks the tool's end may touch there.
  const Pose T_world_base = s.base->truth().toPose();
  const robot::JointVector& last = approach.empty() ? path.back() : approach.back();
  const Eigen::Vector3d tip_world = T_world_base * s.model.forward(last).tip();
  // The bricks the tool enters: under its tip and under its section where its axis crosses the face (an
  // oblique tool's shaft is beside its tip there).
  const robot::ArmFk fk_last = s.model.forward(last);
  const Eigen::Vector3d axis_last = T_world_base.linear() * fk_last.approach();
  Eigen::Vector3d entry = tip_world;
  if (axis_last.z() > 1e-6 && tip_world.z() > 0) entry = tip_world - axis_last * (tip_world.z() / axis_last.z());
  const double r_contact = s.model.params().tool.radius_m + 0.002;
  std::vector<int> contact = s.world.bricksUnder(tip_world, r_contact);
  for (int id : s.world.bricksUnder(entry, r_contact)) {
    if (std::find(contact.begin(), contact.end(), id) == contact.end()) contact.push_back(id);
  }
  const auto idsExcept = [&](const std::vector<int>& ex_ids) {
    std::vector<int> ids;
    for (const sim::Brick* b : s.world.presentBricks()) {
      if (std::find(ex_ids.begin(), ex_ids.end(), b->id) == ex_ids.end()) ids.push_back(b->id);
    }
    return ids;
  };
  const robot::CollisionChecker rest(s.model, s.trueEnvironment(contact), touch);
  robot::Environment contact_env;
  for (int id : contact) contact_env.wall_boxes.push_back(brickBox(s.world.bricks()[id]));
  const robot::CollisionChecker at_contact(s.model, contact_env.transformed(T_world_base.inverse()), touch);

  const auto fail = [&](const robot::CollisionChecker& c, const robot::JointVector& q, double exempt,
                        const std::vector<int>& ids) {
    const robot::CollisionReport rep = c.check(q, exempt);
    ex.collision = true;
    ex.completed = false;
    ex.what = rep.what;
    // Name the brick rather than its index in the checker's list.
    const std::string tag = "wall box ";
    const auto at = ex.what.find(tag);
    if (at != std::string::npos) {
      const std::size_t k = std::stoul(ex.what.substr(at + tag.size()));
      if (k < ids.size()) {
        const sim::Brick& b = s.world.bricks()[ids[k]];
        ex.what = ex.what.substr(0, at) + "brick " + std::to_string(b.id) + " (course " + std::to_string(b.course) +
                  (&c == &at_contact ? ", at the contact)" : ")");
      }
    }
    ++s.collisions;
  };
  // The transit: every state against the whole true world.
  std::vector<robot::JointVector> states{path.front()};
  for (std::size_t i = 1; i < path.size(); ++i) interpolate(path[i - 1], path[i], step, states);
  for (const auto& q : states) {
    if (!rest.isFree(q) || !at_contact.isFree(q)) {
      if (!rest.isFree(q)) {
        fail(rest, q, 0.0, idsExcept(contact));
      } else {
        fail(at_contact, q, 0.0, contact);
      }
      return ex;
    }
  }
  // The approach and push: the contact bricks only see the part of the tool that has not entered them.
  for (const auto& q : approach) {
    const robot::ArmFk fk = s.model.forward(q);
    const Eigen::Vector3d tip = T_world_base * fk.tip();
    const Eigen::Vector3d axis = T_world_base.linear() * fk.approach();
    const double inside = axis.z() > 1e-6 ? std::max(0.0, tip.z() / axis.z()) : 0.0;  // past the face z = 0
    // The tool's capsule ends in a half sphere: the exempt end must reach back far enough that the sphere of
    // the remaining part stays outside the face, r / cos(incidence) along the axis.
    const double exempt = axis.z() > 1e-6 ? inside + (s.model.params().tool.radius_m + 0.001) / axis.z() : 0.0;
    if (!rest.isFree(q)) {
      fail(rest, q, 0.0, idsExcept(contact));
      return ex;
    }
    if (!at_contact.isFree(q, exempt)) {
      fail(at_contact, q, exempt, contact);
      return ex;
    }
  }
  const sim::PushOutcome out = s.world.push(tip_world, s.model.params().tool.radius_m, ++s.pushes, 0.005, &entry);
  s.last.pushed = int(out.pushed.size());
  s.last.fallen = int(out.fallen.size());
  s.last.blocked = int(out.blocked.size());
  s.last.walled_in = int(out.walled_in.size());
  s.last.removed_area_m2 = out.removed_front_area_m2;
  s.removed_area_m2 += out.removed_front_area_m2;
  s.tips.push_back(tip_world);
  if (!out.walled_in.empty()) {
    // The tool went into a brick with a walled-in tube behind its face (issue 8): it hit the tube.
    const sim::Brick& b = s.world.bricks()[out.walled_in.front()];
    ex.collision = true;
    ex.completed = false;
    ex.what = "tool vs walled-in tube " + std::to_string(b.walled_in) + " (behind brick " + std::to_string(b.id) +
              ", course " + std::to_string(b.course) + ")";
    ++s.collisions;
    ++s.walled_in_pushes;
    return ex;
  }
  // Back to park the same way, in the changed world (a brick that fell could now be in the way).
  const robot::CollisionChecker back(s.model, s.trueEnvironment({}), touch);
  std::vector<robot::JointVector> ret;
  for (std::size_t i = path.size(); i-- > 1;) interpolate(path[i], path[i - 1], step, ret);
  for (const auto& q : ret) {
    if (!back.isFree(q)) {
      fail(back, q, 0.0, idsExcept({}));
      return ex;
    }
  }
  return ex;
}

PushTruth SimRobot::lastPush() const { return impl_->last; }

double SimRobot::trueProgress() const {
  const sim::MockupParams& p = impl_->world.params();
  const double total = double(impl_->world.bricks().size()) * p.brick_width_m * p.brick_height_m;
  return total > 0 ? impl_->removed_area_m2 / total : 0.0;
}

Pose SimRobot::trueBase() const { return impl_->base->truth().toPose(); }
Plane SimRobot::trueWallPlane() const { return impl_->world.truePlane(); }

int SimRobot::removableBricks() const {
  int n = 0;
  for (const sim::Brick& b : impl_->world.bricks()) n += b.fixed_by_tube || b.walled_in >= 0 ? 0 : 1;
  return n;
}

int SimRobot::demolishedBricks() const {
  int n = 0;
  for (const sim::Brick& b : impl_->world.bricks()) n += b.removed_at_frame >= 0 ? 1 : 0;
  return n;
}

int SimRobot::collisions() const { return impl_->collisions; }
int SimRobot::walledInPushes() const { return impl_->walled_in_pushes; }
const std::vector<Eigen::Vector3d>& SimRobot::pushTips() const { return impl_->tips; }

sim::DesignationEpisode SimRobot::designationEpisode(const sim::DesignationParams& params, bool no_go_region) const {
  sim::DesignationParams p = params;
  p.kinect = impl_->params.kinect;
  // The episode's draws (supervisor, laser, script, sensor) come from streams of their own purposes.
  return sim::DesignationEpisode(impl_->params.seed, impl_->world, impl_->base->trueCamera(), p, no_go_region);
}
const sim::MockupScenario& SimRobot::world() const { return impl_->world; }
const sim::BasePose& SimRobot::startPose() const { return impl_->start; }

}  // namespace demoseg::autonomy
