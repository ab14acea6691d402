#include "demoseg/autonomy/sim_robot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "demoseg/core/error.hpp"
#include "demoseg/robot/collision.hpp"

namespace demoseg::autonomy {

namespace {
constexpr double kPi = 3.14159265358979323846;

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
  double tilt_cmd = 0, tilt = 0;  // the tilt motor's command and where it stopped (rad)
  int tilts = 0;
  std::vector<Eigen::Vector3d> tips;  // world, the deepest point of every push
  PushTruth last;
  double removed_area_m2 = 0;
  // The streamed arm (moveArmToward): where it is, and the stroke in progress.
  robot::JointVector arm = robot::parkPose();
  bool arm_stopped = false;
  struct Stroke {
    bool active = false, pushed = false;
    std::vector<int> contact;
    double deepest = -std::numeric_limits<double>::infinity();  ///< the tip's deepest z (into the wall)
    Eigen::Vector3d tip = Eigen::Vector3d::Zero(), entry = Eigen::Vector3d::Zero();
  } stroke;

  // A new streamed arm motion (or after the protective stop): no stroke, checkers rebuilt for the world now.
  void startArmMotion() {
    stroke = Stroke{};
    rest.reset();
    at_contact.reset();
  }
  // Checkers for the streamed arm, rebuilt when the world, the base or the contact changes.
  std::unique_ptr<robot::CollisionChecker> rest, at_contact;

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

  static robot::Clearances touch() {
    robot::Clearances c;  // no margins: the truth is contact
    c.obstacle_m = c.wall_m = c.floor_m = c.self_m = 0.0;
    return c;
  }

  // The bricks the tool enters: under its tip and under its section where its axis crosses the face (an
  // oblique tool's shaft is beside its tip there).
  std::vector<int> bricksEntered(const Eigen::Vector3d& tip_world, const Eigen::Vector3d& entry) const {
    const double r_contact = model.params().tool.radius_m + 0.002;
    std::vector<int> contact = world.bricksUnder(tip_world, r_contact);
    for (int id : world.bricksUnder(entry, r_contact)) {
      if (std::find(contact.begin(), contact.end(), id) == contact.end()) contact.push_back(id);
    }
    return contact;
  }

  // Where the tool's axis crosses the face z = 0 (world), and how far past it the tip is along the axis.
  struct ToolInWall {
    Eigen::Vector3d tip, entry;
    Eigen::Vector3d face;  ///< where the axis meets the face plane, before the face as well (streamed strokes)
    double axis_z = 0;     ///< the tool axis' component into the wall (> 0: heading into it)
    double inside = 0;  ///< along the axis, past the face
    double exempt = 0;  ///< how much of the tool's end the contact bricks do not see
  };
  ToolInWall toolInWall(const robot::JointVector& q) const {
    const Pose T_world_base = base->truth().toPose();
    const robot::ArmFk fk = model.forward(q);
    ToolInWall t;
    t.tip = T_world_base * fk.tip();
    const Eigen::Vector3d axis = T_world_base.linear() * fk.approach();
    t.axis_z = axis.z();
    t.entry = t.face = t.tip;
    if (axis.z() > 1e-6) t.face = t.tip - axis * (t.tip.z() / axis.z());
    if (axis.z() > 1e-6 && t.tip.z() > 0) t.entry = t.face;
    t.inside = axis.z() > 1e-6 ? std::max(0.0, t.tip.z() / axis.z()) : 0.0;
    // The tool's capsule ends in a half sphere: the exempt end must reach back far enough that the sphere of
    // the remaining part stays outside the face, r / cos(incidence) along the axis.
    t.exempt = axis.z() > 1e-6 ? t.inside + (model.params().tool.radius_m + 0.001) / axis.z() : 0.0;
    return t;
  }

  std::vector<int> presentExcept(const std::vector<int>& ex_ids) const {
    std::vector<int> ids;
    for (const sim::Brick* b : world.presentBricks()) {
      if (std::find(ex_ids.begin(), ex_ids.end(), b->id) == ex_ids.end()) ids.push_back(b->id);
    }
    return ids;
  }

  // The checker's first violation at q, with a wall box named as its brick (`ids`: the checker's boxes'
  // brick ids); counts the collision.
  std::string collide(const robot::CollisionChecker& c, const robot::JointVector& q, double exempt,
                      const std::vector<int>& ids, bool at_contact_bricks) {
    std::string what = c.check(q, exempt).what;
    const std::string tag = "wall box ";
    const auto at = what.find(tag);
    if (at != std::string::npos) {
      const std::size_t k = std::stoul(what.substr(at + tag.size()));
      if (k < ids.size()) {
        const sim::Brick& b = world.bricks()[ids[k]];
        what = what.substr(0, at) + "brick " + std::to_string(b.id) + " (course " + std::to_string(b.course) +
               (at_contact_bricks ? ", at the contact)" : ")");
      }
    }
    ++collisions;
    return what;
  }

  std::unique_ptr<robot::CollisionChecker> contactChecker(const std::vector<int>& ids) const {
    robot::Environment env;
    for (int id : ids) env.wall_boxes.push_back(brickBox(world.bricks()[id]));
    return std::make_unique<robot::CollisionChecker>(model, env.transformed(base->truth().toPose().inverse()), touch());
  }

  // The push at the end of a stroke: the world changes, the truth is logged. Returns the collision with a
  // walled-in tube behind the pushed face, if any (issue 8).
  std::string push(const Eigen::Vector3d& tip_world, const Eigen::Vector3d& entry) {
    const sim::PushOutcome out = world.push(tip_world, model.params().tool.radius_m, ++pushes, 0.005, &entry);
    last.pushed = int(out.pushed.size());
    last.fallen = int(out.fallen.size());
    last.blocked = int(out.blocked.size());
    last.walled_in = int(out.walled_in.size());
    last.removed_area_m2 = out.removed_front_area_m2;
    last.course_hit = -1;
    for (const auto* ids : {&out.pushed, &out.blocked}) {  // blocked holds the walled-in ones too
      for (int id : *ids) {
        const int c = world.bricks()[id].course;
        if (last.course_hit < 0 || c < last.course_hit) last.course_hit = c;
      }
    }
    removed_area_m2 += out.removed_front_area_m2;
    tips.push_back(tip_world);
    if (out.walled_in.empty()) return "";
    // The tool went into a brick with a walled-in tube behind its face: it hit the tube.
    const sim::Brick& b = world.bricks()[out.walled_in.front()];
    ++collisions;
    ++walled_in_pushes;
    return "tool vs walled-in tube " + std::to_string(b.walled_in) + " (behind brick " + std::to_string(b.id) +
           ", course " + std::to_string(b.course) + ")";
  }

  // The streamed arm's checkers for the current stroke (or the whole world outside one).
  void rebuildStreamCheckers() {
    rest = std::make_unique<robot::CollisionChecker>(model, trueEnvironment(stroke.contact), touch());
    std::vector<int> present;
    for (int id : stroke.contact) {
      if (world.bricks()[id].removed_at_frame < 0) present.push_back(id);
    }
    stroke.contact = present;
    at_contact = contactChecker(stroke.contact);
  }

  // One state of the streamed arm; false (and `what`) on a collision. A stroke lasts while the tool's end is
  // within its radius (and 3 mm) of the face, heading into it, as executeArm's approach does: its contact
  // bricks are those under the tip and where the axis meets the face, the push happens at the deepest tip
  // (along the face normal) once the tool starts back or clears the face.
  bool streamState(const robot::JointVector& q, SimRobot::ArmStep& step) {
    const ToolInWall t = toolInWall(q);
    const bool near = t.axis_z > 1e-6 && t.tip.z() > -(model.params().tool.radius_m + 0.003);
    if (stroke.active && !stroke.pushed && (!near || t.tip.z() < stroke.deepest - 0.001)) {
      stroke.pushed = true;
      step.pushed = true;
      const std::string hit = push(stroke.tip, stroke.entry);
      if (!hit.empty()) {
        step.collision = true;
        step.what = hit;
        return false;
      }
      rebuildStreamCheckers();
    }
    if (stroke.active && !near) {
      stroke = Stroke{};
      rebuildStreamCheckers();
    }
    if (near) {
      stroke.active = true;
      if (!stroke.pushed) {
        bool grew = false;
        for (int id : bricksEntered(t.tip, t.face)) {
          if (std::find(stroke.contact.begin(), stroke.contact.end(), id) == stroke.contact.end()) {
            stroke.contact.push_back(id);
            grew = true;
          }
        }
        if (t.tip.z() >= stroke.deepest) {
          stroke.deepest = t.tip.z();
          stroke.tip = t.tip;
          stroke.entry = t.entry;
        }
        if (grew) rebuildStreamCheckers();
      }
    }
    if (!rest) rebuildStreamCheckers();
    if (!rest->isFree(q)) {
      step.collision = true;
      step.what = collide(*rest, q, 0.0, presentExcept(stroke.contact), false);
      return false;
    }
    const double exempt = stroke.active ? t.exempt : 0.0;
    if (!at_contact->isFree(q, exempt)) {
      step.collision = true;
      step.what = collide(*at_contact, q, exempt, stroke.contact, true);
      return false;
    }
    return true;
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

SimRobotParams simWall(std::uint64_t seed, double width_m, double height_m, int tubes, int walled_in,
                       const Eigen::Vector3d* brick) {
  SimRobotParams sp;
  sp.seed = seed;
  if (tubes < -1) throw ParameterError("tubes: must be >= 0 (or -1, the mock-up's fixed tubes)");
  if (walled_in < 0) throw ParameterError("walled-in tubes: must be >= 0");
  if (!(width_m >= 0) || !(height_m >= 0)) throw ParameterError("wall width and height: must be >= 0 (0: the mock-up's)");
  sp.wall.tube_count = tubes;
  sp.wall.walled_in_tubes = walled_in;
  if (width_m > 0 || height_m > 0 || brick) {
    const Eigen::Vector3d b = brick ? *brick : Eigen::Vector3d(sp.wall.brick_width_m, sp.wall.brick_height_m, sp.wall.brick_depth_m);
    const double w = width_m > 0 ? width_m : sp.wall.bricks_per_course * sp.wall.brick_width_m;
    const double h = height_m > 0 ? height_m : sp.wall.courses * sp.wall.brick_height_m;
    sp.wall.setWall(w, h, b);
  }
  return sp;
}

SimRobot::SimRobot(const SimRobotParams& params) : impl_(std::make_unique<Impl>(params)) {
  params.kinect.validate();
  if (!(params.camera_tilt_max_deg >= 0 && params.camera_tilt_max_deg < 90) ||
      !(params.camera_tilt_error_deg >= 0 && params.camera_tilt_error_deg < 10) ||
      !(params.camera_tilt_reading_deg >= 0 && params.camera_tilt_reading_deg < 10)) {
    throw ParameterError("SimRobotParams: camera_tilt_max_deg must be in [0, 90), camera_tilt_error_deg and "
                         "camera_tilt_reading_deg in [0, 10)");
  }
}
SimRobot::~SimRobot() = default;

const robot::YoubotModel& SimRobot::model() const { return impl_->model; }

Snapshot SimRobot::snapshot() {
  Impl& s = *impl_;
  s.base->wait();
  sim::Rng rng = sim::Rng::stream(s.params.seed, 0x5A4E, static_cast<std::uint64_t>(s.snapshots++));
  const double pivot = s.model.params().kinect_tilt_pivot_m;
  sim::RenderedFrame f = sim::renderKinect(s.world.scene(), s.base->trueCamera() * robot::kinectTiltMotion(s.tilt, pivot),
                                           s.params.kinect, rng);
  Snapshot out;
  out.depth = std::move(f.depth);
  out.rgb = std::move(f.rgb);
  out.camera = s.params.kinect.camera;
  if (s.params.camera_tilt_max_deg > 0) {
    sim::Rng acc = sim::Rng::stream(s.params.seed, 0x7118, static_cast<std::uint64_t>(s.snapshots));
    out.camera_tilt_rad = s.tilt + acc.normal(0.0, s.params.camera_tilt_reading_deg * kPi / 180.0);
  }
  out.odometry_camera = s.base->odometryCamera() * robot::kinectTiltMotion(out.camera_tilt_rad, pivot);
  out.time_s = s.base->time();
  return out;
}

double SimRobot::maxCameraTilt() const { return impl_->params.camera_tilt_max_deg * kPi / 180.0; }

void SimRobot::tiltCamera(double tilt_rad) {
  Impl& s = *impl_;
  const double max = maxCameraTilt();
  if (!std::isfinite(tilt_rad) || std::abs(tilt_rad) > max + 1e-9) {
    throw ParameterError("SimRobot::tiltCamera: " + std::to_string(tilt_rad * 180.0 / kPi) +
                         " deg is outside the motor's range of +-" + std::to_string(s.params.camera_tilt_max_deg) + " deg");
  }
  if (tilt_rad == s.tilt_cmd) return;  // the motor does not move
  s.tilt_cmd = tilt_rad;
  sim::Rng rng = sim::Rng::stream(s.params.seed, 0x7117, static_cast<std::uint64_t>(s.tilts++));
  s.tilt = tilt_rad + rng.normal(0.0, s.params.camera_tilt_error_deg * kPi / 180.0);
}

double SimRobot::trueCameraTilt() const { return impl_->tilt; }

Pose SimRobot::odometryBase() const { return impl_->base->odometry().toPose(); }

void SimRobot::moveBase(double dx_m, double dz_m, double dyaw_rad) {
  if (!std::isfinite(dx_m) || !std::isfinite(dz_m) || !std::isfinite(dyaw_rad)) {
    throw ParameterError("SimRobot::moveBase: non-finite motion command");
  }
  impl_->base->move(dx_m, dz_m, dyaw_rad);
  impl_->rest.reset();  // the streamed arm's world is in the base frame
  impl_->at_contact.reset();
}

ArmExecution SimRobot::executeArm(const std::vector<robot::JointVector>& path,
                                  const std::vector<robot::JointVector>& approach) {
  Impl& s = *impl_;
  ArmExecution ex;
  s.last = PushTruth{};
  if (path.empty()) return ex;
  const double step = s.params.arm_check_step_rad;
  // Where the push ends, and which bricks the tool's end may touch there.
  const Impl::ToolInWall end = s.toolInWall(approach.empty() ? path.back() : approach.back());
  const std::vector<int> contact = s.bricksEntered(end.tip, end.entry);
  const robot::CollisionChecker rest(s.model, s.trueEnvironment(contact), Impl::touch());
  const std::unique_ptr<robot::CollisionChecker> at_contact = s.contactChecker(contact);
  const auto fail = [&](const robot::CollisionChecker& c, const robot::JointVector& q, double exempt) {
    const bool at = &c == at_contact.get();
    ex.collision = true;
    ex.completed = false;
    ex.what = s.collide(c, q, exempt, at ? contact : s.presentExcept(contact), at);
    return ex;
  };
  // The transit: every state against the whole true world.
  std::vector<robot::JointVector> states{path.front()};
  for (std::size_t i = 1; i < path.size(); ++i) robot::interpolateJoints(path[i - 1], path[i], step, states);
  for (const auto& q : states) {
    if (!rest.isFree(q)) return fail(rest, q, 0.0);
    if (!at_contact->isFree(q)) return fail(*at_contact, q, 0.0);
  }
  // The approach and push: the contact bricks only see the part of the tool that has not entered them.
  for (const auto& q : approach) {
    const double exempt = s.toolInWall(q).exempt;
    if (!rest.isFree(q)) return fail(rest, q, 0.0);
    if (!at_contact->isFree(q, exempt)) return fail(*at_contact, q, exempt);
  }
  const std::string hit = s.push(end.tip, end.entry);
  if (!hit.empty()) {
    ex.collision = true;
    ex.completed = false;
    ex.what = hit;
    return ex;
  }
  // Back to park the same way, in the changed world (a brick that fell could now be in the way).
  const robot::CollisionChecker back(s.model, s.trueEnvironment({}), Impl::touch());
  std::vector<robot::JointVector> ret;
  for (std::size_t i = path.size(); i-- > 1;) robot::interpolateJoints(path[i], path[i - 1], step, ret);
  for (const auto& q : ret) {
    if (!back.isFree(q)) return fail(back, q, 0.0);
  }
  return ex;
}

double SimRobot::odometryScaleError() const { return impl_->base->scaleError(); }
const robot::JointVector& SimRobot::arm() const { return impl_->arm; }
bool SimRobot::armStopped() const { return impl_->arm_stopped; }

void SimRobot::recoverToPark() {
  Impl& s = *impl_;
  s.arm = robot::parkPose();
  s.arm_stopped = false;
  s.startArmMotion();
}

SimRobot::ArmStep SimRobot::moveArmToward(const robot::JointVector& q, double max_rad) {
  Impl& s = *impl_;
  ArmStep out;
  if (!q.allFinite() || !(max_rad >= 0)) throw ParameterError("SimRobot::moveArmToward: non-finite target or step");
  if (s.arm_stopped) return out;
  const robot::JointVector d = q - s.arm;
  if (d.norm() == 0) return out;
  if ((s.arm - robot::parkPose()).norm() < 1e-9) {
    // Leaving park: a new arm motion, in the world as it is now (the base may have moved since the last one).
    s.last = PushTruth{};
    s.startArmMotion();
  }
  const robot::JointVector target = d.norm() <= max_rad ? q : robot::JointVector(s.arm + d * (max_rad / d.norm()));
  std::vector<robot::JointVector> states;
  robot::interpolateJoints(s.arm, target, s.params.arm_check_step_rad, states);
  for (const auto& x : states) {
    if (!s.streamState(x, out)) {
      s.arm = x;
      s.arm_stopped = true;
      return out;
    }
    s.arm = x;
  }
  return out;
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
  for (const sim::Brick& b : impl_->world.bricks()) n += b.held() ? 0 : 1;
  return n;
}

std::vector<std::pair<int, double>> SimRobot::standingRemovable() const {
  std::vector<std::pair<int, double>> out;
  for (const sim::Brick& b : impl_->world.bricks()) {
    if (!b.held() && b.removed_at_frame < 0) out.emplace_back(b.course, b.centre().x());
  }
  return out;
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
