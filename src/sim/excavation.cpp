#include "demoseg/sim/excavation.hpp"

#include <algorithm>
#include <cmath>

#include "demoseg/core/error.hpp"
#include "scene_json.hpp"

namespace demoseg::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

using TubeSpec = WallTubeSpec;

// Services left on the wall while it is dug around them: they stay, and the digging goes on behind them.
const TubeSpec kTubes[] = {
    {true, -0.65, -0.05, -0.30, 0.020, {165, 165, 170}},
    {false, -0.25, 0.40, -0.48, 0.015, {225, 120, 40}},
    {true, -0.44, -0.06, 0.28, 0.0125, {184, 115, 51}},
};

double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + s * ab)).norm();
}

}  // namespace

double Dig::depthAt(double x, double y) const {
  const double r = segmentDistance({x, y}, a, b) / radius_m;
  if (r >= 1.0) return 0.0;
  const double q = 1.0 - r * r;
  return depth_m * q * q;
}

double Dig::volume() const {
  // Round ends together make one full crater: int_0^R d (1 - r^2/R^2)^2 2 pi r dr = pi R^2 d / 3. Along the
  // segment, the cross-section is int_-R^R d (1 - y^2/R^2)^2 dy = 16 R d / 15.
  return depth_m * (kPi * radius_m * radius_m / 3.0 + (b - a).norm() * 16.0 * radius_m / 15.0);
}

ExcavationScenario::ExcavationScenario(std::uint64_t, Mode mode, const ExcavationParams& p) : params_(p), mode_(mode) {
  if (!(p.cell_m > 0 && p.region_x_max > p.region_x_min && p.region_y_max > p.region_y_min)) {
    throw ParameterError("sim::ExcavationScenario: need cell_m > 0 and a non-empty region");
  }
  if (!(p.cap_m > p.linear_until_m && p.linear_until_m > 0)) {
    throw ParameterError("sim::ExcavationScenario: need 0 < linear_until_m < cap_m");
  }
  // A room wall, wider and taller than any view of it (its sides are not modelled), on the floor.
  wall_.x_min = -2.0;
  wall_.x_max = 2.0;
  wall_.y_min = -2.5;
  wall_.y_max = 0.0;
  wall_.z_front = 0.0;
  wall_.z_back = 0.25;
  wall_.cell_m = p.cell_m;
  // Two cells of margin keep the grid's border nodes at zero depth: the dug surface meets the intact face
  // continuously.
  wall_.grid_x0 = p.region_x_min - 2 * p.cell_m;
  wall_.grid_y0 = p.region_y_min - 2 * p.cell_m;
  wall_.nx = static_cast<int>(std::ceil((p.region_x_max - p.region_x_min) / p.cell_m)) + 5;
  wall_.ny = static_cast<int>(std::ceil((p.region_y_max - p.region_y_min) / p.cell_m)) + 5;
  wall_.depth_m.assign(static_cast<std::size_t>(wall_.nx) * wall_.ny, 0.0);
  wall_.label = kWall;
  wall_.albedo = {176, 170, 160};  // grey concrete
  wall_.id = 100;
  for (const TubeSpec& t : kTubes) {
    tubes_.push_back(tubeOnWall(t, 200 + static_cast<int>(tubes_.size())));
  }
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
  room({-2.0, 0.0, -3.1}, {2.0, 0.05, 0.0}, {120, 118, 112});  // floor in front of the wall
  room({-2.0, -2.5, -3.1}, {-1.9, 0.0, 0.0}, plaster);
  room({1.9, -2.5, -3.1}, {2.0, 0.0, 0.0}, plaster);
  room({-2.0, -2.55, -3.1}, {2.0, -2.5, 0.0}, {232, 232, 232});
  room({-2.0, -2.5, -3.1}, {2.0, 0.0, -3.0}, plaster);
  rebuildScene();
}

double ExcavationScenario::saturate(double d) const {
  const double l = params_.linear_until_m, span = params_.cap_m - params_.linear_until_m;
  return d <= l ? d : l + span * std::tanh((d - l) / span);
}

void ExcavationScenario::rasterize() {
  std::vector<double> raw(wall_.depth_m.size(), 0.0);
  for (const Dig& d : digs_) {
    const double x0 = std::min(d.a.x(), d.b.x()) - d.radius_m, x1 = std::max(d.a.x(), d.b.x()) + d.radius_m;
    const double y0 = std::min(d.a.y(), d.b.y()) - d.radius_m, y1 = std::max(d.a.y(), d.b.y()) + d.radius_m;
    const int i0 = std::max(0, static_cast<int>(std::floor((x0 - wall_.grid_x0) / wall_.cell_m)));
    const int i1 = std::min(wall_.nx - 1, static_cast<int>(std::ceil((x1 - wall_.grid_x0) / wall_.cell_m)));
    const int j0 = std::max(0, static_cast<int>(std::floor((y0 - wall_.grid_y0) / wall_.cell_m)));
    const int j1 = std::min(wall_.ny - 1, static_cast<int>(std::ceil((y1 - wall_.grid_y0) / wall_.cell_m)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        raw[static_cast<std::size_t>(j) * wall_.nx + i] +=
            d.depthAt(wall_.grid_x0 + i * wall_.cell_m, wall_.grid_y0 + j * wall_.cell_m);
      }
  }
  for (std::size_t k = 0; k < raw.size(); ++k) wall_.depth_m[k] = saturate(raw[k]);
}

void ExcavationScenario::rebuildScene() {
  scene_ = Scene();
  for (const Box& b : room_) scene_.addBox(b);
  for (const Tube& t : tubes_) scene_.addTube(t);
  scene_.setHeightField(wall_);
  scene_.build();
}

std::vector<Cylinder> ExcavationScenario::obstacles() const {
  std::vector<Cylinder> out;
  for (const Tube& t : tubes_) out.push_back(t.cylinder);
  return out;
}

BasePose ExcavationScenario::startPose() const { return BasePose{0.0, -(params_.standoff_m + params_.camera_forward_m), 0.0}; }

RobotParams ExcavationScenario::robotParams() const {
  RobotParams r;
  r.T_base_camera = kinectMount(params_.camera_height_m, params_.camera_forward_m, params_.camera_target_height_m,
                                params_.standoff_m);
  return r;
}

double ExcavationScenario::analyticVolume() const {
  double v = 0;
  for (const Dig& d : digs_) v += d.volume();
  return v;
}

StepRecord ExcavationScenario::advance(int frame, const BasePose& true_base, Rng& rng) {
  StepRecord rec;
  rec.frame = frame;
  const ExcavationParams& p = params_;
  const double before = wall_.excavatedVolume();
  depth_before_step_ = wall_.depth_m;
  if (mode_ == Mode::VolumePair) {
    if (frame == 1) {
      // Three disjoint digs, each shallower than linear_until_m, away from the tubes: the removed volume is
      // then the sum of their closed-form volumes (up to the grid's bilinear sampling, see volume-pair docs).
      digs_.push_back(Dig{{-0.12, -0.30}, {-0.12, -0.30}, 0.080, 0.040, 1});
      digs_.push_back(Dig{{0.14, -0.20}, {0.14, -0.20}, 0.050, 0.025, 1});
      digs_.push_back(Dig{{-0.20, -0.56}, {0.15, -0.56}, 0.030, 0.030, 1});
    }
  } else {
    // The tool works near where the robot stands; craters overlap older ones and deepen them.
    const int n = static_cast<int>(rng.uniformInt(p.craters_min, p.craters_max));
    for (int i = 0; i < n; ++i) {
      Dig d;
      d.frame = frame;
      d.radius_m = rng.uniform(p.crater_radius_min_m, p.crater_radius_max_m);
      d.depth_m = rng.uniform(p.crater_depth_min_m, p.crater_depth_max_m);
      const double x = std::clamp(true_base.x + rng.uniform(-0.4, 0.4), p.region_x_min + d.radius_m, p.region_x_max - d.radius_m);
      const double y = rng.uniform(p.region_y_min + d.radius_m, p.region_y_max - d.radius_m);
      d.a = d.b = Eigen::Vector2d(x, y);
      digs_.push_back(d);
    }
    const double grow = rng.uniform(p.trench_growth_min_m, p.trench_growth_max_m);
    const double x_end = p.region_x_max - p.trench_radius_m;
    if (trench_ < 0) {
      Dig t;
      t.frame = frame;
      t.radius_m = p.trench_radius_m;
      t.depth_m = p.trench_deepen_m;
      t.a = Eigen::Vector2d(p.trench_x_start_m, p.trench_y_m);
      t.b = Eigen::Vector2d(std::min(x_end, p.trench_x_start_m + grow), p.trench_y_m);
      trench_ = static_cast<int>(digs_.size());
      digs_.push_back(t);
    } else {
      Dig& t = digs_[trench_];
      t.b.x() = std::min(x_end, t.b.x() + grow);
      t.depth_m = std::min(p.trench_depth_max_m, t.depth_m + p.trench_deepen_m);
    }
  }
  rasterize();
  rebuildScene();
  const double after = wall_.excavatedVolume();
  rec.removed_volume_m3 = after - before;
  rec.cumulative_removed_volume_m3 = after;
  rec.max_depth_m = wall_.maxDepth();
  return rec;
}

std::optional<double> ExcavationScenario::lastRemovedVolumeWhere(
    const std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)>& in_view) const {
  if (depth_before_step_.size() != wall_.depth_m.size()) return 0.0;  // no advance() yet
  // The same trapezoid weights as HeightFieldWall::excavatedVolume, so that an all-true in_view gives
  // removed_volume_m3 exactly.
  double sum = 0.0;
  for (int j = 0; j < wall_.ny; ++j) {
    const double wy = (j == 0 || j == wall_.ny - 1) ? 0.5 : 1.0, y = wall_.grid_y0 + j * wall_.cell_m;
    for (int i = 0; i < wall_.nx; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * wall_.nx + i;
      const double dh = wall_.depth_m[k] - depth_before_step_[k];
      if (dh == 0.0) continue;
      const double x = wall_.grid_x0 + i * wall_.cell_m;
      if (!in_view({x, y, wall_.z_front + depth_before_step_[k]}, {x, y, wall_.z_front + wall_.depth_m[k]})) continue;
      sum += wy * ((i == 0 || i == wall_.nx - 1) ? 0.5 : 1.0) * dh;
    }
  }
  return sum * wall_.cell_m * wall_.cell_m;
}

double ExcavationScenario::plannedMove(int, const BasePose& odometry_base, Rng& rng) {
  if (mode_ == Mode::VolumePair) return 0.0;
  return params_.sweep.next(odometry_base.x, rng);
}

std::string ExcavationScenario::sceneJson(const SceneContext& ctx, const std::vector<StepRecord>& steps) const {
  nlohmann::json j = detail::commonSceneJson(*this, ctx, steps);
  const ExcavationParams& p = params_;
  nlohmann::json digs = nlohmann::json::array();
  for (const Dig& d : digs_) {
    digs.push_back({{"a", {d.a.x(), d.a.y()}},
                    {"b", {d.b.x(), d.b.y()}},
                    {"radius_m", d.radius_m},
                    {"depth_m", d.depth_m},
                    {"first_frame", d.frame},
                    {"volume_alone_m3", d.volume()}});
  }
  j["excavation"] = {
      {"surface", "z = h(x, y) >= 0 behind the intact face z = 0; h bilinear on the grid below, 0 outside it"},
      {"grid", {{"x0", wall_.grid_x0}, {"y0", wall_.grid_y0}, {"cell_m", wall_.cell_m}, {"nx", wall_.nx}, {"ny", wall_.ny}}},
      {"region", {p.region_x_min, p.region_y_min, p.region_x_max, p.region_y_max}},
      {"profile", "depth * (1 - (r / radius)^2)^2, r = distance to segment a-b; digs add, then saturate"},
      {"linear_until_m", p.linear_until_m},
      {"cap_m", p.cap_m},
      {"wall_z_back", wall_.z_back},
      {"digs_final", digs}};
  if (mode_ == Mode::VolumePair) {
    const double exact = wall_.excavatedVolume(), analytic = analyticVolume();
    j["volume_pair"] = {{"removed_volume_m3", exact},
                        {"removed_volume_analytic_m3", analytic},
                        {"relative_difference", (exact - analytic) / analytic},
                        {"method", "removed_volume_m3 integrates the rendered bilinear height field exactly "
                                   "(trapezoid weights); removed_volume_analytic_m3 is the closed form of the "
                                   "three disjoint digs"}};
  }
  return j.dump(1) + "\n";
}

}  // namespace demoseg::sim
