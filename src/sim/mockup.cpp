#include "demoseg/sim/mockup.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "demoseg/core/error.hpp"
#include "scene_json.hpp"

namespace demoseg::sim {
namespace {

// Overlaps shorter than this (metres) are contact, not overlap: bricks touching edge to edge.
constexpr double kContact_m = 1e-3;

// How many bricks one stance's pushes bring out: 1 to 4 (issue 3), mostly one or two. The mean, 1.78,
// leaves the wall partly standing after 29 steps, as in the paper's "partially demolished state" (Fig. 8).
constexpr double kPushCountProbability[4] = {0.50, 0.30, 0.12, 0.08};

double overlap(double a0, double a1, double b0, double b1) { return std::min(a1, b1) - std::max(a0, b0); }

using TubeSpec = WallTubeSpec;

// The tubes of the mock-up, fixed onto the front face (axis one radius in front of it). Two vertical and two
// horizontal, radii 1 to 2 cm (plastic and copper pipes); horizontal ones run along the middle of a course.
const TubeSpec kTubes[] = {
    {true, -0.395, -0.025, -0.215, 0.020, {165, 165, 170}},   // grey PVC downpipe
    {true, -0.370, -0.070, 0.245, 0.0125, {184, 115, 51}},    // copper pipe
    {false, -0.160, 0.190, -0.1125, 0.015, {225, 120, 40}},   // orange conduit, course 2
    {false, -0.140, 0.170, -0.3375, 0.010, {235, 235, 228}},  // white cable duct, course 7
};

// N tubes laid out from the seed (MockupParams::tube_count): vertical and horizontal in turn, each over
// 40-90 % of the wall's extent along it, radius 1-2 cm, horizontal ones along the middle of a course, and
// parallel ones at least 8 cm apart (a pipe run leaves room for its clamps).
std::vector<TubeSpec> randomTubes(const MockupParams& p, std::uint64_t seed) {
  static const Colour kColours[] = {{165, 165, 170}, {184, 115, 51}, {225, 120, 40}, {235, 235, 228}};
  Rng rng = Rng::stream(seed, 0x7B0E);
  const double half_w = 0.5 * p.wallWidth(), height = p.wallHeight();
  std::vector<TubeSpec> out;
  for (int k = 0; k < p.tube_count; ++k) {
    const bool vertical = k % 2 == 0;
    for (int attempt = 0; attempt < 50; ++attempt) {
      TubeSpec t{};
      t.vertical = vertical;
      t.radius_m = rng.uniform(0.010, 0.020);
      t.albedo = kColours[k % 4];
      const double extent = vertical ? height : 2 * half_w;
      const double len = rng.uniform(0.4, 0.9) * extent;
      const double start = rng.uniform(0.0, extent - len);
      if (vertical) {
        t.along_min_m = -height + start;  // y is down: the wall spans y in [-height, 0]
        t.along_max_m = t.along_min_m + len;
        t.across_m = rng.uniform(-half_w + 0.06, half_w - 0.06);
      } else {
        t.along_min_m = -half_w + start;
        t.along_max_m = t.along_min_m + len;
        const int course = static_cast<int>(rng.uniformInt(0, p.courses - 1));
        t.across_m = -(course + 0.5) * p.brick_height_m;
      }
      bool clear = true;
      for (const TubeSpec& o : out) {
        if (o.vertical == t.vertical && std::abs(o.across_m - t.across_m) < 0.08 &&
            overlap(o.along_min_m, o.along_max_m, t.along_min_m, t.along_max_m) > 0) {
          clear = false;
        }
      }
      if (clear) {
        out.push_back(t);
        break;
      }
    }
  }
  return out;
}

}  // namespace

void MockupParams::setWall(double width_m, double height_m, const Eigen::Vector3d& brick) {
  if (!(width_m > 0 && height_m > 0 && brick.minCoeff() > 0)) {
    throw ParameterError("sim::MockupParams::setWall: wall and brick sizes must be positive");
  }
  brick_width_m = brick.x();
  brick_height_m = brick.y();
  brick_depth_m = brick.z();
  bricks_per_course = std::max(1, static_cast<int>(std::lround(width_m / brick_width_m)));
  courses = std::max(1, static_cast<int>(std::lround(height_m / brick_height_m)));
}

double SweepPlan::next(double x_m, Rng& rng) {
  const double step = rng.uniform(step_min_m, step_max_m);
  if (std::abs(x_m + direction * step) > half_range_m) direction = -direction;
  return direction * step;
}

MockupScenario::MockupScenario(std::uint64_t seed, const MockupParams& p) : params_(p) {
  if (p.bricks_per_course <= 0 || p.courses <= 0 || !(p.brick_width_m > 0 && p.brick_height_m > 0 && p.brick_depth_m > 0)) {
    throw ParameterError("sim::MockupScenario: brick counts and sizes must be positive");
  }
  if (!(p.standoff_m >= 0.5)) throw ParameterError("sim::MockupScenario: standoff_m must be >= 0.5 (Kinect minimum range)");
  // Per-brick wood tone: each brick is a different piece of wood. From its own stream so that the colours do
  // not depend on anything else in the run.
  Rng tone = Rng::stream(seed, 0x70AE);
  const double w = p.brick_width_m, h = p.brick_height_m;
  for (int c = 0; c < p.courses; ++c) {
    const double shift = p.running_bond ? (c % 2 == 0 ? -0.25 : 0.25) * w : 0.0;
    const double x0 = -0.5 * p.bricks_per_course * w + shift;
    for (int i = 0; i < p.bricks_per_course; ++i) {
      Brick b;
      b.id = static_cast<int>(bricks_.size());
      b.course = c;
      b.index = i;
      b.min = Eigen::Vector3d(x0 + i * w, -(c + 1) * h, 0.0);
      b.max = Eigen::Vector3d(x0 + (i + 1) * w, -c * h, p.brick_depth_m);
      const double k = 0.88 + 0.24 * tone.uniform();
      const Colour base{196, 148, 96};
      for (int ch = 0; ch < 3; ++ch) b.albedo[ch] = static_cast<std::uint8_t>(std::min(255.0, std::round(base[ch] * k)));
      bricks_.push_back(b);
    }
  }
  const std::vector<TubeSpec> specs =
      p.tube_count < 0 ? std::vector<TubeSpec>(std::begin(kTubes), std::end(kTubes)) : randomTubes(p, seed);
  for (const TubeSpec& t : specs) {
    tubes_.push_back(tubeOnWall(t, 200 + static_cast<int>(tubes_.size())));
    // A brick is held by the tube's clamps if the tube's footprint on the wall covers part of its face.
    const double fx0 = t.vertical ? t.across_m - t.radius_m : t.along_min_m;
    const double fx1 = t.vertical ? t.across_m + t.radius_m : t.along_max_m;
    const double fy0 = t.vertical ? t.along_min_m : t.across_m - t.radius_m;
    const double fy1 = t.vertical ? t.along_max_m : t.across_m + t.radius_m;
    for (Brick& b : bricks_) {
      if (overlap(b.min.x(), b.max.x(), fx0, fx1) > kContact_m && overlap(b.min.y(), b.max.y(), fy0, fy1) > kContact_m) {
        b.fixed_by_tube = true;
      }
    }
  }
  // The room: floor, a back wall room_depth_m behind the wall's front face, side walls, ceiling and the wall
  // behind the robot, so that every ray ends on something (a closed room, as indoors).
  const double back = p.room_depth_m;
  const auto room = [&](Eigen::Vector3d lo, Eigen::Vector3d hi, Colour c) {
    Box b;
    b.min = lo;
    b.max = hi;
    b.label = kOther;
    b.albedo = c;
    b.id = 1000 + static_cast<int>(room_.size());
    room_.push_back(b);
  };
  const Colour plaster{212, 206, 194};
  room({-1.7, 0.0, -3.1}, {1.7, 0.05, back + 0.1}, {120, 118, 112});  // floor
  room({-1.7, -2.5, back}, {1.7, 0.0, back + 0.1}, plaster);          // back wall
  room({-1.7, -2.5, -3.1}, {-1.6, 0.0, back + 0.1}, plaster);         // left wall
  room({1.6, -2.5, -3.1}, {1.7, 0.0, back + 0.1}, plaster);           // right wall
  room({-1.7, -2.55, -3.1}, {1.7, -2.5, back + 0.1}, {232, 232, 232});  // ceiling
  room({-1.7, -2.5, -3.1}, {1.7, 0.0, -3.0}, plaster);                // wall behind the robot
  if (p.walled_in_tubes > 0) {
    // Their own stream: the rest of the wall is the same with or without them.
    Rng rng = Rng::stream(seed, 0xD1A1);
    const double half_w = 0.5 * p.bricks_per_course * w - (p.running_bond ? 0.25 * w : 0.0);
    walled_in_ = layoutWalledInTubes(*this, p.walled_in_tubes, half_w - 0.035, p.wallHeight() - 0.035, rng, 2);
    if (static_cast<int>(walled_in_.size()) < p.walled_in_tubes) {
      throw DataError("sim::MockupScenario: no layout for " + std::to_string(p.walled_in_tubes) +
                      " walled-in tube(s) on this wall (seed " + std::to_string(seed) + ")");
    }
    for (const WalledInTube& t : walled_in_)
      for (int id : t.bricks_in_front) bricks_[id].walled_in = t.id;
  }
  rebuildScene();
}

void MockupScenario::rebuildScene() {
  scene_ = Scene();
  for (const Box& b : room_) scene_.addBox(b);
  for (const Brick& br : bricks_) {
    if (br.removed_at_frame >= 0) continue;
    Box b;
    b.min = br.min;
    b.max = br.max;
    b.label = kWall;
    b.albedo = br.albedo;
    b.id = br.id;
    scene_.addBox(b);
  }
  for (const Tube& t : tubes_) scene_.addTube(t);
  scene_.build();
}

Plane MockupScenario::truePlane() const { return Plane(Eigen::Vector3d(0, 0, -1), 0.0); }

std::vector<Cylinder> MockupScenario::obstacles() const {
  std::vector<Cylinder> out;
  for (const Tube& t : tubes_) out.push_back(t.cylinder);
  return out;
}

BasePose MockupScenario::startPose() const { return BasePose{0.0, -(params_.standoff_m + params_.camera_forward_m), 0.0}; }

RobotParams MockupScenario::robotParams() const {
  RobotParams r;
  const double wall_mid_height = 0.5 * params_.courses * params_.brick_height_m;
  r.T_base_camera = kinectMount(params_.camera_height_m, params_.camera_forward_m, wall_mid_height, params_.standoff_m);
  return r;
}

bool MockupScenario::supported(int id, int ignoring) const {
  const Brick& b = bricks_[id];
  if (b.course == 0 || b.held()) return true;
  for (const Brick& s : bricks_) {
    if (s.course != b.course - 1 || s.id == ignoring || !present(s.id)) continue;
    if (overlap(s.min.x(), s.max.x(), b.min.x(), b.max.x()) > kContact_m) return true;
  }
  return false;
}

bool MockupScenario::removable(int id, const BasePose& base) const {
  const Brick& b = bricks_[id];
  if (!present(id) || b.held()) return false;
  if (std::abs(b.centre().x() - base.x) > params_.reach_m) return false;
  // The wooden bricks stay put when a neighbour is pushed out (friction), but one with nothing left under
  // it would fall: such pushes are not planned.
  for (const Brick& a : bricks_) {
    if (a.course != b.course + 1 || !present(a.id)) continue;
    if (overlap(a.min.x(), a.max.x(), b.min.x(), b.max.x()) > kContact_m && !supported(a.id, id)) return false;
  }
  return true;
}

bool MockupScenario::adjacentToHole(int id) const {
  const Brick& b = bricks_[id];
  for (const Brick& o : bricks_) {
    if (present(o.id) || std::abs(o.course - b.course) > 1 || o.id == id) continue;
    const double ox = overlap(o.min.x(), o.max.x(), b.min.x(), b.max.x());
    if ((o.course == b.course && ox > -kContact_m) || (o.course != b.course && ox > kContact_m)) return true;
  }
  return false;
}

StepRecord MockupScenario::advance(int frame, const BasePose& true_base, Rng& rng) {
  StepRecord rec;
  rec.frame = frame;
  const double u = rng.uniform();
  int want = 4;
  double acc = 0;
  for (int i = 0; i < 4; ++i) {
    acc += kPushCountProbability[i];
    if (u < acc) {
      want = i + 1;
      break;
    }
  }
  for (int n = 0; n < want; ++n) {
    // Demolition works from openings outward: bricks next to a hole, or on top of the wall, come loose
    // more easily; after the first push of a stance the arm keeps working at the same opening.
    std::vector<std::pair<int, double>> cand;
    double total = 0;
    for (const Brick& b : bricks_) {
      if (!removable(b.id, true_base)) continue;
      double weight = 1.0;
      if (adjacentToHole(b.id)) weight = 4.0;
      else if (b.course == params_.courses - 1) weight = 2.0;
      if (n > 0 && !adjacentToHole(b.id)) weight *= 0.05;
      cand.emplace_back(b.id, weight);
      total += weight;
    }
    if (cand.empty()) break;  // nothing left in reach: fewer bricks this step (recorded as such)
    double pick = rng.uniform() * total;
    int chosen = cand.back().first;
    for (const auto& [id, weight] : cand) {
      if (pick < weight) {
        chosen = id;
        break;
      }
      pick -= weight;
    }
    bricks_[chosen].removed_at_frame = frame;
    rec.removed_bricks.push_back(chosen);
  }
  std::sort(rec.removed_bricks.begin(), rec.removed_bricks.end());
  rec.removed_volume_m3 = static_cast<double>(rec.removed_bricks.size()) * params_.brick_width_m *
                          params_.brick_height_m * params_.brick_depth_m;
  rebuildScene();
  return rec;
}

std::vector<const Brick*> MockupScenario::presentBricks() const {
  std::vector<const Brick*> out;
  for (const Brick& b : bricks_) {
    if (present(b.id)) out.push_back(&b);
  }
  return out;
}

std::vector<int> MockupScenario::bricksUnder(const Eigen::Vector3d& p, double tool_radius_m) const {
  std::vector<int> out;
  for (const Brick& b : bricks_) {
    if (!present(b.id)) continue;
    // Distance from the tool's axis to the face rectangle, in the wall plane.
    const double dx = std::max({b.min.x() - p.x(), 0.0, p.x() - b.max.x()});
    const double dy = std::max({b.min.y() - p.y(), 0.0, p.y() - b.max.y()});
    if (std::hypot(dx, dy) <= tool_radius_m - kContact_m) out.push_back(b.id);
  }
  return out;
}

PushOutcome MockupScenario::push(const Eigen::Vector3d& tip, double tool_radius_m, int frame, double min_penetration_m,
                                 const Eigen::Vector3d* entry) {
  PushOutcome out;
  std::vector<int> hit = bricksUnder(tip, tool_radius_m);
  if (entry) {
    for (int id : bricksUnder(*entry, tool_radius_m)) {
      if (std::find(hit.begin(), hit.end(), id) == hit.end()) hit.push_back(id);
    }
  }
  std::sort(hit.begin(), hit.end());
  for (int id : hit) {
    const Brick& b = bricks_[id];
    if (tip.z() < b.min.z() + min_penetration_m || tip.z() > b.max.z() + tool_radius_m) continue;
    // A walled-in tube holds its bricks as clamps do, and the tool that pushes one hits the tube.
    (b.held() ? out.blocked : out.pushed).push_back(b.id);
    if (b.walled_in >= 0) out.walled_in.push_back(b.id);
  }
  for (int id : out.pushed) bricks_[id].removed_at_frame = frame;
  // Bricks resting on nothing fall; each fall can leave the course above without support.
  for (bool again = !out.pushed.empty(); again;) {
    again = false;
    for (const Brick& b : bricks_) {
      if (present(b.id) && !supported(b.id, -1)) {
        bricks_[b.id].removed_at_frame = frame;
        out.fallen.push_back(b.id);
        again = true;
      }
    }
  }
  out.removed_front_area_m2 = double(out.pushed.size() + out.fallen.size()) * params_.brick_width_m * params_.brick_height_m;
  if (!out.pushed.empty()) rebuildScene();
  return out;
}

double MockupScenario::plannedMove(int, const BasePose& odometry_base, Rng& rng) {
  return params_.sweep.next(odometry_base.x, rng);
}

std::string MockupScenario::sceneJson(const SceneContext& ctx, const std::vector<StepRecord>& steps) const {
  nlohmann::json j = detail::commonSceneJson(*this, ctx, steps);
  const MockupParams& p = params_;
  j["wall"] = {{"bricks_per_course", p.bricks_per_course},
               {"courses", p.courses},
               {"brick_size_m", {p.brick_width_m, p.brick_height_m, p.brick_depth_m}},
               {"running_bond", p.running_bond},
               {"front_face_z", 0.0},
               {"back_face_z", p.brick_depth_m},
               {"room_back_wall_z", p.room_depth_m}};
  nlohmann::json bricks = nlohmann::json::array();
  for (const Brick& b : bricks_) {
    nlohmann::json e = {{"id", b.id},
                        {"course", b.course},
                        {"index", b.index},
                        {"min", detail::vec3(b.min)},
                        {"max", detail::vec3(b.max)},
                        {"fixed_by_tube", b.fixed_by_tube}};
    if (b.walled_in >= 0) e["walled_in_tube"] = b.walled_in;
    // Only removals that happened within the run's frames are ground truth of this dataset.
    e["removed_at_frame"] = b.removed_at_frame >= 0 && b.removed_at_frame < ctx.frames ? nlohmann::json(b.removed_at_frame)
                                                                                        : nlohmann::json(nullptr);
    bricks.push_back(e);
  }
  j["bricks"] = bricks;
  return j.dump(1) + "\n";
}

std::vector<Cylinder> WalledInTube::cylinders() const {
  std::vector<Cylinder> out;
  for (std::size_t i = 1; i < axis.size(); ++i) {
    Cylinder c;
    c.point = 0.5 * (axis[i - 1] + axis[i]);
    c.direction = (axis[i] - axis[i - 1]).normalized();
    c.length = (axis[i] - axis[i - 1]).norm();
    c.radius = radius_m;
    out.push_back(c);
  }
  return out;
}

namespace {
// Way-points must lie this far inside the wall's outline and this far beyond a visible tube's surface.
constexpr double kTargetMarginEdge_m = 0.035;
constexpr double kTargetMarginTube_m = 0.03;

double pointSegment2(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  return (a + t * ab - p).norm();
}
}  // namespace

bool designationTargetClear(const MockupScenario& wall, double x, double y) {
  const MockupParams& p = wall.params();
  // Courses alternate by a quarter brick: the full-course outline is 0.25 w narrower on each side.
  const double half_w = 0.5 * p.bricks_per_course * p.brick_width_m - (p.running_bond ? 0.25 * p.brick_width_m : 0.0);
  const double height = p.courses * p.brick_height_m;
  if (std::abs(x) > half_w - kTargetMarginEdge_m || y > -kTargetMarginEdge_m || y < -height + kTargetMarginEdge_m) return false;
  for (const Tube& t : wall.tubes()) {
    const Cylinder& c = t.cylinder;
    const Eigen::Vector3d a = c.point - 0.5 * c.length * c.direction, b = c.point + 0.5 * c.length * c.direction;
    if (pointSegment2({x, y}, {a.x(), a.y()}, {b.x(), b.y()}) < c.radius + kTargetMarginTube_m) return false;
  }
  return true;
}

std::vector<WalledInTube> layoutWalledInTubes(const MockupScenario& wall, int count, double x_half_m, double y_top_m,
                                              Rng& rng, int min_free_bricks) {
  const MockupParams& mp = wall.params();
  const double depth = 0.5 * mp.brick_depth_m;  // the axis in the middle of the bricks
  const double X = x_half_m, Y = y_top_m, y_low = 0.035;
  std::vector<WalledInTube> out;
  // Their corners are where the supervisor will point, so they must be good targets; the runs between may
  // pass behind the visible tubes (services cross).
  for (int attempt = 0; attempt < 2000 && static_cast<int>(out.size()) < count; ++attempt) {
    const int kind = static_cast<int>(rng.uniformInt(0, 2));
    std::vector<Eigen::Vector2d> corners;
    if (kind == 0) {
      const double y = rng.uniform(-Y, -y_low), len = rng.uniform(0.2, 0.45), x0 = rng.uniform(-X, X - len);
      corners = {{x0, y}, {x0 + len, y}};
    } else if (kind == 1) {
      const double x = rng.uniform(-X, X), len = rng.uniform(0.2, 0.33), y0 = rng.uniform(-Y, -y_low - len);
      corners = {{x, y0}, {x, y0 + len}};
    } else {
      const double y = rng.uniform(-Y, -y_low), lx = rng.uniform(0.12, 0.3), x0 = rng.uniform(-X, X - lx);
      const double ly = rng.uniform(0.1, 0.25) * (rng.bernoulli(0.5) ? 1 : -1);
      corners = {{x0, y}, {x0 + lx, y}, {x0 + lx, y + ly}};
    }
    bool ok = true;
    for (const auto& c : corners) ok = ok && designationTargetClear(wall, c.x(), c.y());
    for (const auto& other : out)
      for (const auto& a : other.axis)
        for (const auto& c : corners) ok = ok && (Eigen::Vector2d(a.x(), a.y()) - c).norm() > 0.06;
    if (!ok) continue;
    WalledInTube t;
    t.id = static_cast<int>(out.size());
    t.radius_m = rng.uniform(0.006, 0.010);
    t.depth_m = depth;
    for (const auto& c : corners) t.axis.emplace_back(c.x(), c.y(), depth);
    int free_bricks = 0;
    for (const Brick& b : wall.bricks()) {
      bool in_front = false;
      for (std::size_t i = 1; i < t.axis.size(); ++i) {
        const Eigen::Vector2d a(t.axis[i - 1].x(), t.axis[i - 1].y()), e(t.axis[i].x(), t.axis[i].y());
        // The brick's face rectangle comes within the tube's radius of its axis (a 2D box-segment test by
        // sampling the segment at 2 mm).
        const int n = std::max(2, static_cast<int>((e - a).norm() / 0.002));
        for (int s = 0; s <= n && !in_front; ++s) {
          const Eigen::Vector2d q = a + (e - a) * (static_cast<double>(s) / n);
          const double dx = std::max({b.min.x() - q.x(), 0.0, q.x() - b.max.x()});
          const double dy = std::max({b.min.y() - q.y(), 0.0, q.y() - b.max.y()});
          in_front = std::hypot(dx, dy) < t.radius_m;
        }
      }
      if (in_front) {
        t.bricks_in_front.push_back(b.id);
        free_bricks += b.fixed_by_tube ? 0 : 1;
      }
    }
    if (free_bricks < min_free_bricks) continue;
    out.push_back(t);
  }
  return out;
}

}  // namespace demoseg::sim
