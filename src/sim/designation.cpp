#include "demoseg/sim/designation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "demoseg/core/error.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/sim/simulate.hpp"
#include "scene_json.hpp"

namespace demoseg::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Random streams of the designation run (Rng::stream purposes), apart from those of simulate().
enum Stream : std::uint64_t { kLayoutStream = 0xD1, kScriptStream = 0xD2, kTremorStream = 0xD3, kSensorStream = 0xD4 };

// The same light as the Kinect renderer's diffuse shading (kinect.cpp), for the tubes' specular highlights.
const Eigen::Vector3d kToLight = Eigen::Vector3d(0.3, -1.0, -0.6).normalized();
constexpr double kSpecular = 1.2;     // peak specular reflectance over full scale (glossy PVC, copper)
constexpr double kShininess = 25.0;   // Blinn-Phong exponent: a streak a few pixels wide on a 2 cm tube

// Reference spot for SpotOptics::core_peak: a beam of 2.25 mm radius (a pointer at 1.5 m) seen from 1.5 m.
constexpr double kRefBeam_m = 0.00225;
constexpr double kRefFootprint_m = 1.5 / 580.0;

double minJerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}

}  // namespace

std::array<double, 3> laserChannelWeights(LaserColour c) {
  // A Bayer sensor's colour filters overlap: 650 nm passes the red filter and leaks a little into green and
  // blue; 532 nm is green, with some blue and a trace of red.
  return c == LaserColour::Red650 ? std::array<double, 3>{1.0, 0.09, 0.06} : std::array<double, 3>{0.10, 1.0, 0.22};
}

namespace {
template <bool Window>
void composite(RgbImage* img, const SpotAppearance& s) {
  const double reach = 4.0 * std::max(s.core_sigma_px, s.halo_sigma_px);
  int u0 = 0, u1 = img->width - 1, v0 = 0, v1 = img->height - 1;
  if (Window) {
    u0 = std::max(u0, static_cast<int>(std::floor(s.pixel.x() - reach)));
    u1 = std::min(u1, static_cast<int>(std::ceil(s.pixel.x() + reach)));
    v0 = std::max(v0, static_cast<int>(std::floor(s.pixel.y() - reach)));
    v1 = std::min(v1, static_cast<int>(std::ceil(s.pixel.y() + reach)));
  }
  const double ic = -0.5 / (s.core_sigma_px * s.core_sigma_px), ih = -0.5 / (s.halo_sigma_px * s.halo_sigma_px);
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const double r2 = (u - s.pixel.x()) * (u - s.pixel.x()) + (v - s.pixel.y()) * (v - s.pixel.y());
      const double e = 255.0 * (s.core_peak * std::exp(r2 * ic) + s.halo_peak * std::exp(r2 * ih));
      if (e < 0.5 * 0.05) continue;  // below a twentieth of a level in the strongest channel
      std::uint8_t* px = &img->data[img->index(u, v)];
      for (int c = 0; c < 3; ++c) px[c] = static_cast<std::uint8_t>(std::min(255.0, std::round(px[c] + e * s.weights[c])));
    }
  }
}
}  // namespace

void compositeSpot(RgbImage* img, const SpotAppearance& s) { composite<true>(img, s); }
void compositeSpotFullFrame(RgbImage* img, const SpotAppearance& s) { composite<false>(img, s); }

void DesignationParams::validate() const {
  auto bad = [](const std::string& what) { throw ParameterError("sim::DesignationParams: " + what); };
  if (!(camera_standoff_m >= 0.6 && camera_standoff_m <= 3.5)) bad("camera_standoff_m must be in 0.6..3.5 m");
  if (!(frame_rate_hz > 0)) bad("frame_rate_hz must be > 0");
  if (!(tremor_rms_rad >= 0 && tremor_rms_rad < 0.05)) bad("tremor_rms_rad must be in 0..0.05 rad");
  if (!(tremor_correlation >= 0 && tremor_correlation < 1)) bad("tremor_correlation must be in [0, 1)");
  if (!(dwell_time_s > 0.5 && dwell_time_s <= 5)) bad("dwell_time_s must be in (0.5, 5] s");
  if (!(dwell_radius_m > 0)) bad("dwell_radius_m must be > 0");
  if (laser < -1 || laser > 1) bad("laser must be -1 (from the seed), 0 (red) or 1 (green)");
  if (!(supervisor_min_m >= 1.0 && supervisor_max_m >= supervisor_min_m && supervisor_max_m <= 5))
    bad("need 1 <= supervisor_min_m <= supervisor_max_m <= 5 m");
  if (depth_variants < 1 || depth_variants > 64) bad("depth_variants must be in 1..64");
  kinect.validate();
}

// ---- the static scene -------------------------------------------------------------------------------------

namespace {
MockupParams designationMockup(const DesignationParams& p) {
  MockupParams m;
  m.standoff_m = p.camera_standoff_m;
  return m;
}
}  // namespace

DesignationScenario::DesignationScenario(std::uint64_t seed, const DesignationParams& params)
    : mockup_(seed, designationMockup(params)) {
  params.validate();
  Rng rng = Rng::stream(seed, kLayoutStream);
  // One or two walled-in tubes: a horizontal run, a vertical run or an L (horizontal, then up or down).
  const int count = rng.bernoulli(0.5) ? 2 : 1;
  walled_in_ = layoutWalledInTubes(mockup_, count, 0.3, 0.37, rng);
  if (walled_in_.empty()) throw DataError("sim::DesignationScenario: no walled-in tube layout found (seed " + std::to_string(seed) + ")");
  // A red toolbox on the floor beside the wall: saturated red, the colour of a red laser's halo.
  toolbox_.min = Eigen::Vector3d(0.45, -0.18, -0.38);
  toolbox_.max = Eigen::Vector3d(0.75, 0.0, -0.12);
  toolbox_.label = kOther;
  toolbox_.albedo = {205, 28, 24};
  toolbox_.id = 3000;
  scene_ = mockup_.scene();
  if (params.distractors) scene_.addBox(toolbox_);
  scene_.build();
}

bool DesignationScenario::targetClear(double x, double y) const { return designationTargetClear(mockup_, x, y); }

StepRecord DesignationScenario::advance(int frame, const BasePose&, Rng&) {
  StepRecord r;
  r.frame = frame;
  return r;
}

std::string DesignationScenario::sceneJson(const SceneContext& ctx, const std::vector<StepRecord>& steps) const {
  nlohmann::json j = nlohmann::json::parse(mockup_.sceneJson(ctx, steps));
  j["scenario"] = name();
  nlohmann::json tubes = nlohmann::json::array();
  for (const WalledInTube& t : walled_in_) {
    nlohmann::json axis = nlohmann::json::array(), cyl = nlohmann::json::array();
    for (const auto& a : t.axis) axis.push_back(detail::vec3(a));
    const auto cs = t.cylinders();
    for (std::size_t i = 0; i < cs.size(); ++i) cyl.push_back(detail::cylinderJson(cs[i], static_cast<int>(i)));
    tubes.push_back({{"id", t.id}, {"axis", axis}, {"radius", t.radius_m}, {"depth_m", t.depth_m},
                     {"cylinders", cyl}, {"bricks_in_front", t.bricks_in_front}});
  }
  j["walled_in_tubes"] = tubes;
  j["red_object"] = {{"type", "box"}, {"min", detail::vec3(toolbox_.min)}, {"max", detail::vec3(toolbox_.max)},
                     {"albedo", {toolbox_.albedo[0], toolbox_.albedo[1], toolbox_.albedo[2]}}};
  return j.dump(1) + "\n";
}

// ---- the episode ------------------------------------------------------------------------------------------

namespace {
struct Phase {
  enum Kind { Off, Move, Hold } kind = Off;
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();
  double t0 = 0, t1 = 0;
  int dwell = -1;
  bool pause = false;
  Eigen::Vector2d aim(double t) const {
    if (kind != Move) return a;
    return a + (b - a) * minJerk((t - t0) / std::max(t1 - t0, 1e-9));
  }
};
}  // namespace

DesignationEpisode::DesignationEpisode(std::uint64_t seed, int frames, const DesignationParams& params)
    : params_(params), seed_(seed), own_(std::make_shared<const DesignationScenario>(seed, params)) {
  if (frames <= 0) throw ParameterError("sim::DesignationEpisode: frames must be > 0");
  wall_ = &own_->mockup();
  scene_ = &own_->scene();
  tubes_ = &own_->walledInTubes();
  Robot robot(own_->robotParams(), own_->startPose(), Rng::stream(seed, kSensorStream, 999));
  T_world_camera_ = robot.trueCamera();
  setUp(frames, true);
}

DesignationEpisode::DesignationEpisode(std::uint64_t seed, const MockupScenario& wall, const Pose& T_world_camera,
                                       const DesignationParams& params, bool no_go_region)
    : params_(params), seed_(seed), wall_(&wall), scene_(&wall.scene()), tubes_(&wall.walledInTubes()) {
  params.validate();
  if (wall.walledInTubes().empty()) throw ParameterError("sim::DesignationEpisode: the wall has no walled-in tube to designate");
  T_world_camera_ = T_world_camera;
  setUp(0, no_go_region);
}

const DesignationScenario& DesignationEpisode::scenario() const {
  if (!own_) throw DataError("sim::DesignationEpisode::scenario: this episode runs on a given wall, not its own scenario");
  return *own_;
}

void DesignationEpisode::setUp(int frames, bool no_go_region) {
  const DesignationParams& params = params_;
  const std::uint64_t seed = seed_;
  Rng layout = Rng::stream(seed, kScriptStream, 0);
  laser_ = params.laser == 1 ? LaserColour::Green532
           : params.laser == 0 ? LaserColour::Red650
                               : (layout.bernoulli(0.5) ? LaserColour::Green532 : LaserColour::Red650);
  const double side = layout.bernoulli(0.5) ? 1.0 : -1.0;
  hand_ = Eigen::Vector3d(side * layout.uniform(0.4, 0.9), -layout.uniform(1.1, 1.5),
                          -layout.uniform(params.supervisor_min_m, params.supervisor_max_m));
  for (int i = 0; i < params.depth_variants; ++i) {
    Rng sensor = Rng::stream(seed, kSensorStream, static_cast<std::uint64_t>(i));
    RenderedFrame f = renderKinect(*scene_, T_world_camera_, params.kinect, sensor);
    if (i == 0) {
      background_ = std::move(f.rgb);
      labels_ = std::move(f.labels);
    }
    depth_.push_back(std::move(f.depth));
  }
  if (params.distractors) addSpecularHighlights();
  Rng script_rng = Rng::stream(seed, kScriptStream, 1);
  script(script_rng, frames, no_go_region);
}

void DesignationEpisode::addSpecularHighlights() {
  const CameraIntrinsics& cam = params_.kinect.camera;
  const Eigen::Vector3d C = T_world_camera_.translation();
  const Eigen::Matrix3d R = T_world_camera_.rotation();
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      // Only the tubes are glossy; the renderer's colours are recomputed nowhere else.
      Hit hit;
      const Eigen::Vector3d d = R * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0).normalized();
      if (!(*scene_).intersect(Ray{C, d}, 0.0, 50.0, &hit) || hit.label != kObstacle) continue;
      const Eigen::Vector3d h = (kToLight - d).normalized();
      const double spec = kSpecular * std::pow(std::max(0.0, hit.normal.dot(h)), kShininess);
      for (int c = 0; c < 3; ++c) {
        auto& px = background_.at(u, v, c);
        px = static_cast<std::uint8_t>(std::min(255.0, std::round(px + 255.0 * spec)));
      }
    }
  }
}

void DesignationEpisode::script(Rng& rng, int frames, bool no_go_region) {
  const DesignationParams& p = params_;
  // frames <= 0: one pass over what is to be designated, and the frames it takes.
  const bool one_pass = frames <= 0;
  const double duration = one_pass ? 1e9 : frames / p.frame_rate_hz;
  std::vector<Phase> phases;
  double t = 0;
  auto push = [&](Phase ph, double len) {
    ph.t0 = t;
    ph.t1 = t + len;
    t += len;
    phases.push_back(ph);
  };
  auto moveTo = [&](Eigen::Vector2d& at, const Eigen::Vector2d& to) {
    Phase m;
    m.kind = Phase::Move;
    m.a = at;
    m.b = to;
    push(m, 0.4 + (to - at).norm() / 0.5);  // a brisk hand: 0.5 m/s on the wall plus the reaction
    at = to;
  };
  // What the supervisor designates: each walled-in tube (open) and one no-go polygon (closed), in an order
  // drawn from the seed, repeated until the run's frames are used up.
  struct Plan {
    bool closed;
    int tube;
    std::vector<Eigen::Vector2d> targets;
  };
  std::vector<Plan> plans;
  for (const auto& tube : *tubes_) {
    Plan pl{false, tube.id, {}};
    for (const auto& a : tube.axis) pl.targets.emplace_back(a.x(), a.y());
    if (rng.bernoulli(0.5)) std::reverse(pl.targets.begin(), pl.targets.end());
    plans.push_back(pl);
  }
  for (int attempt = 0; no_go_region && attempt < 5000; ++attempt) {
    const Eigen::Vector2d c(rng.uniform(-0.25, 0.25), rng.uniform(-0.33, -0.07));
    const double a = rng.uniform(0.04, 0.09), b = rng.uniform(0.035, 0.07);
    const int n = rng.bernoulli(0.3) ? 3 : 4;
    std::vector<Eigen::Vector2d> poly;
    const double phase0 = rng.uniform(0, 2 * kPi);
    for (int i = 0; i < n; ++i) {
      const double ang = phase0 + 2 * kPi * i / n + rng.uniform(-0.2, 0.2);
      poly.emplace_back(c.x() + a * std::cos(ang), c.y() + b * std::sin(ang));
    }
    bool ok = true;
    for (const auto& q : poly) ok = ok && designationTargetClear(*wall_, q.x(), q.y());
    for (const auto& pl : plans)
      for (const auto& tq : pl.targets)
        for (const auto& q : poly) ok = ok && (tq - q).norm() > 0.05;
    if (!ok) continue;
    Plan pl{true, -1, poly};
    pl.targets.push_back(poly.front());
    plans.push_back(pl);
    break;
  }
  for (std::size_t i = plans.size(); i > 1; --i) std::swap(plans[i - 1], plans[static_cast<std::size_t>(rng.uniformInt(0, static_cast<long long>(i) - 1))]);

  push(Phase{}, rng.uniform(0.5, 1.0));  // pointer off at the start
  Eigen::Vector2d at = Eigen::Vector2d::Zero();
  for (std::size_t s = 0; one_pass ? s < plans.size() : t < duration; ++s) {
    const Plan& pl = plans[s % plans.size()];
    SequenceTruth seq;
    seq.closed = pl.closed;
    seq.tube = pl.tube;
    if (pl.closed)
      for (std::size_t i = 0; i + 1 < pl.targets.size(); ++i) seq.polygon.emplace_back(pl.targets[i].x(), pl.targets[i].y(), 0.0);
    // Switched on somewhere near the first target, then a short hold (not a dwell) while finding the wall.
    const double ang = rng.uniform(0, 2 * kPi), off = rng.uniform(0.08, 0.15);
    at = pl.targets.front() + off * Eigen::Vector2d(std::cos(ang), std::sin(ang));
    at.x() = std::clamp(at.x(), -0.3, 0.3);
    at.y() = std::clamp(at.y(), -0.38, -0.03);
    // Holds (switching on, pauses) are on the bricks: a spot resting on a tube's specular highlight merges
    // with it into one clipped streak, which no single-frame detector can split (docs/hri.md, known limits).
    for (int tries = 0; tries < 50 && !designationTargetClear(*wall_, at.x(), at.y()); ++tries) {
      const double a2 = rng.uniform(0, 2 * kPi), o2 = rng.uniform(0.08, 0.15);
      at = pl.targets.front() + o2 * Eigen::Vector2d(std::cos(a2), std::sin(a2));
    }
    Phase hold;
    hold.kind = Phase::Hold;
    hold.a = at;
    hold.pause = true;
    push(hold, rng.uniform(0.2, 0.5));
    for (const auto& target : pl.targets) {
      // Sometimes a pause on the way, shorter than a dwell by a clear margin and away from every target.
      const Eigen::Vector2d from = at;
      if ((target - from).norm() > 0.12 && rng.bernoulli(0.4)) {
        const Eigen::Vector2d dir = (target - from).normalized(), perp(-dir.y(), dir.x());
        const Eigen::Vector2d m = from + rng.uniform(0.4, 0.6) * (target - from) + rng.uniform(-0.03, 0.03) * perp;
        bool clear = designationTargetClear(*wall_, m.x(), m.y());
        for (const auto& q : pl.targets) clear = clear && (q - m).norm() > 0.05;
        if (clear) {
          moveTo(at, m);
          Phase ps;
          ps.kind = Phase::Hold;
          ps.a = m;
          ps.pause = true;
          push(ps, rng.uniform(0.3, std::max(0.35, p.dwell_time_s - 0.8)));
        }
      }
      const std::size_t move_index = phases.size();
      moveTo(at, target);
      DwellTruth d;
      d.index = static_cast<int>(dwells_.size());
      d.sequence = static_cast<int>(sequences_.size());
      // The tremor-free spot enters R on the way in: the first millisecond of the move within R.
      const Phase& mv = phases[move_index];
      d.start_s = mv.t1;
      for (double tt = mv.t0; tt <= mv.t1; tt += 1e-3) {
        if ((mv.aim(tt) - target).norm() <= p.dwell_radius_m) {
          d.start_s = tt;
          break;
        }
      }
      d.arrive_s = t;
      // The supervisor holds until the acknowledgement, then reacts; now and then the spot blinks out briefly
      // (a finger slipping on the button, a passing hand): shorter than the detector's 200 ms tolerance.
      const double hold_s = p.dwell_time_s + rng.uniform(0.3, 0.6);
      Phase dw;
      dw.kind = Phase::Hold;
      dw.a = target;
      dw.dwell = d.index;
      if (rng.bernoulli(0.3)) {
        const double before = rng.uniform(0.6, 1.6), blink = rng.uniform(1.5, 4.5) / p.frame_rate_hz;
        push(dw, before);
        Phase bl;
        bl.dwell = d.index;
        push(bl, blink);
        push(dw, hold_s - before - blink);
      } else {
        push(dw, hold_s);
      }
      d.end_s = t;
      d.complete = d.end_s <= duration;
      dwells_.push_back(d);
      seq.dwells.push_back(d.index);
    }
    // Away and off: a gap longer than the grammar's sequence gap.
    const double ang2 = rng.uniform(0, 2 * kPi);
    Eigen::Vector2d away = at + rng.uniform(0.05, 0.08) * Eigen::Vector2d(std::cos(ang2), std::sin(ang2));
    moveTo(at, away);
    push(Phase{}, rng.uniform(2.0, 3.0));
    sequences_.push_back(seq);
  }

  if (one_pass) frames = static_cast<int>(std::ceil(t * p.frame_rate_hz));
  // Per frame: the tremor (AR(1) per axis), the beam, where it hits, whether the camera sees it.
  Rng tremor = Rng::stream(seed_, kTremorStream);
  const double rho = p.tremor_correlation, innov = p.tremor_rms_rad * std::sqrt(1.0 - rho * rho);
  Eigen::Vector2d jitter(p.tremor_rms_rad * tremor.normal(), p.tremor_rms_rad * tremor.normal());
  const Pose T_cw = T_world_camera_.inverse();
  const Eigen::Vector3d C = T_world_camera_.translation();
  const CameraIntrinsics& cam = p.kinect.camera;
  std::size_t ph = 0;
  truth_.resize(static_cast<std::size_t>(frames));
  for (int k = 0; k < frames; ++k) {
    const double tk = time(k);
    if (k > 0) jitter = rho * jitter + Eigen::Vector2d(innov * tremor.normal(), innov * tremor.normal());
    while (ph + 1 < phases.size() && tk >= phases[ph].t1) ++ph;
    const Phase& cur = phases[ph];
    SpotTruth& st = truth_[static_cast<std::size_t>(k)];
    if (cur.kind == Phase::Off) continue;
    const Eigen::Vector2d aim2 = cur.aim(tk);
    const Eigen::Vector3d dir = (Eigen::Vector3d(aim2.x(), aim2.y(), 0.0) - hand_).normalized();
    const Eigen::Vector3d e1 = dir.cross(Eigen::Vector3d::UnitY()).normalized(), e2 = dir.cross(e1);
    const Eigen::Vector3d beam = (dir + jitter.x() * e1 + jitter.y() * e2).normalized();
    Hit hit;
    if (!(*scene_).intersect(Ray{hand_, beam}, 0.0, 50.0, &hit)) continue;
    st.on = true;
    st.dwell = cur.dwell;
    st.pause = cur.pause;
    st.world = hand_ + hit.t * beam;
    st.camera = T_cw * st.world;
    if (st.camera.z() <= 0) continue;
    st.pixel = Eigen::Vector2d(cam.fx * st.camera.x() / st.camera.z() + cam.cx, cam.fy * st.camera.y() / st.camera.z() + cam.cy);
    if (st.pixel.x() < 0 || st.pixel.y() < 0 || st.pixel.x() > cam.width - 1 || st.pixel.y() > cam.height - 1) continue;
    const Eigen::Vector3d to = st.world - C;
    st.visible = !(*scene_).occluded(Ray{C, to.normalized()}, 0.0, to.norm() - 2e-3);
  }
  // When each dwell began, by the dwell's own definition applied to the true spot (tremor included): the
  // earliest frame from which, up to the hand's arrival, the spot stays within R of the target apart from
  // excursions or blinks shorter than 200 ms. (The tremor-free entry into R is kept as enter_s.)
  auto dwellStart = [&](const DwellTruth& d) {
    const int arrive = std::min(frames - 1, static_cast<int>(std::floor(d.arrive_s * p.frame_rate_hz)));
    double start = d.arrive_s, last_in = time(arrive) + 1.0 / p.frame_rate_hz;
    for (int k = arrive; k >= 0; --k) {
      const SpotTruth& st = truth_[static_cast<std::size_t>(k)];
      if (last_in - time(k) > 0.2 + 1.0 / p.frame_rate_hz) break;
      if (st.on && (st.world - d.target_world).norm() <= p.dwell_radius_m) {
        start = time(k);
        last_in = time(k);
      }
    }
    return start;
  };
  // The dwell targets: where the tremor-free beam meets the wall.
  for (DwellTruth& d : dwells_) {
    const Phase* hold = nullptr;
    for (const Phase& q : phases)
      if (q.dwell == d.index && q.kind == Phase::Hold) hold = &q;
    const Eigen::Vector3d dir = (Eigen::Vector3d(hold->a.x(), hold->a.y(), 0.0) - hand_).normalized();
    Hit hit;
    d.target_world = (*scene_).intersect(Ray{hand_, dir}, 0.0, 50.0, &hit) ? Eigen::Vector3d(hand_ + hit.t * dir)
                                                                                  : Eigen::Vector3d(hold->a.x(), hold->a.y(), 0.0);
    d.target_camera = T_cw * d.target_world;
    d.enter_s = d.start_s;
    d.start_s = dwellStart(d);
  }
}

SpotAppearance DesignationEpisode::appearance(int k) const {
  const SpotTruth& st = truth(k);
  const SpotOptics& o = params_.optics;
  SpotAppearance s;
  s.pixel = st.pixel;
  s.weights = laserChannelWeights(laser_);
  const double beam = o.beam_radius_m + 0.5 * o.divergence_rad * (st.world - hand_).norm();
  const double footprint = st.camera.z() / params_.kinect.camera.fx;  // metres per pixel at the spot
  s.core_sigma_px = std::hypot(o.psf_px, 0.5 * beam / footprint);
  s.halo_sigma_px = std::hypot(o.psf_px, (o.halo_sigma_m + o.halo_per_beam * beam) / footprint);
  // What a pixel collects: the beam's power over the larger of the beam's and the pixel's footprint, times the
  // surface's reflectance (its grey level in the background, relative to mid-grey).
  const int u = std::clamp(static_cast<int>(std::lround(st.pixel.x())), 0, background_.width - 1);
  const int v = std::clamp(static_cast<int>(std::lround(st.pixel.y())), 0, background_.height - 1);
  const double grey = (background_.at(u, v, 0) + background_.at(u, v, 1) + background_.at(u, v, 2)) / (3.0 * 128.0);
  const double albedo = std::clamp(grey, 0.3, 2.0);
  const double ref = kRefBeam_m * kRefBeam_m + kRefFootprint_m * kRefFootprint_m;
  s.core_peak = o.core_peak * albedo * ref / (beam * beam + footprint * footprint);
  s.halo_peak = o.halo_peak * albedo;
  return s;
}

void DesignationEpisode::render(int k, RgbImage* out) const {
  *out = background_;
  if (truth(k).visible) compositeSpot(out, appearance(k));
}

std::string DesignationEpisode::sceneJson() const {
  SceneContext ctx;
  ctx.seed = seed_;
  ctx.frames = frames();
  ctx.kinect = params_.kinect;
  ctx.robot = scenario().robotParams();
  std::vector<StepRecord> steps(1);
  ctx.true_base.push_back(scenario().startPose());
  ctx.odometry_base.push_back(scenario().startPose());
  nlohmann::json j = nlohmann::json::parse(scenario().sceneJson(ctx, steps));
  nlohmann::json d;
  d["frame_rate_hz"] = params_.frame_rate_hz;
  d["laser"] = laser_ == LaserColour::Red650 ? "red" : "green";
  d["wavelength_nm"] = laser_ == LaserColour::Red650 ? 650 : 532;
  d["supervisor"] = detail::vec3(hand_);
  d["supervisor_distance_m"] = -hand_.z();
  d["tremor_rms_rad"] = params_.tremor_rms_rad;
  d["tremor_correlation"] = params_.tremor_correlation;
  d["dwell_time_s"] = params_.dwell_time_s;
  d["dwell_radius_m"] = params_.dwell_radius_m;
  d["depth_variants"] = params_.depth_variants;
  d["coordinates"] = "world frame unless named *_camera (camera frame of every frame: the robot stands still)";
  nlohmann::json dw = nlohmann::json::array();
  for (const DwellTruth& x : dwells_)
    dw.push_back({{"index", x.index}, {"sequence", x.sequence}, {"target", detail::vec3(x.target_world)},
                  {"target_camera", detail::vec3(x.target_camera)}, {"start_time", x.start_s}, {"enter_time", x.enter_s},
                  {"arrive_time", x.arrive_s}, {"end_time", x.end_s}, {"complete", x.complete}});
  d["dwells"] = dw;
  nlohmann::json sq = nlohmann::json::array();
  for (const SequenceTruth& s : sequences_) {
    nlohmann::json poly = nlohmann::json::array();
    for (const auto& q : s.polygon) poly.push_back(detail::vec3(q));
    sq.push_back({{"kind", s.closed ? "no_go_region" : "walled_in_tube"}, {"closed", s.closed},
                  {"tube", s.tube < 0 ? nlohmann::json(nullptr) : nlohmann::json(s.tube)}, {"dwells", s.dwells},
                  {"polygon", poly}});
  }
  d["sequences"] = sq;
  nlohmann::json spots = nlohmann::json::array();
  for (int k = 0; k < frames(); ++k) {
    const SpotTruth& st = truth(k);
    nlohmann::json e = {{"frame", k}, {"on", st.on}, {"visible", st.visible}, {"dwell", st.dwell}};
    e["pixel"] = st.visible ? nlohmann::json::array({st.pixel.x(), st.pixel.y()}) : nlohmann::json(nullptr);
    e["point_camera"] = st.on ? detail::vec3(st.camera) : nlohmann::json(nullptr);
    spots.push_back(e);
  }
  d["spots"] = spots;
  j["designation"] = d;
  return j.dump(1) + "\n";
}

// ---- the dataset ------------------------------------------------------------------------------------------

SimulateResult simulateDesignation(const SimulateParams& p, const std::function<void(int)>& progress) {
  const auto t_start = std::chrono::steady_clock::now();
  const int n = p.frames.value_or(defaultFrames(p.scenario));
  DesignationParams dp;
  dp.kinect = p.kinect;
  const auto t0 = std::chrono::steady_clock::now();
  const DesignationEpisode episode(p.seed, n, dp);
  const double render_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  io::DatasetWriter writer(p.out, p.kinect.camera);
  const Pose camera = episode.camera();
  RgbImage rgb;
  SimulateResult result;
  double composite_total = 0;
  for (int k = 0; k < n; ++k) {
    const auto c0 = std::chrono::steady_clock::now();
    episode.render(k, &rgb);
    composite_total += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - c0).count();
    writer.writeFrame(episode.time(k), episode.depth(k), camera, &rgb, &episode.labels(), &camera);
    if (progress) progress(k);
  }
  writer.writeScene(episode.sceneJson());
  writer.finish();
  result.frames = n;
  result.render_ms_mean = (render_ms + composite_total) / n;
  result.render_ms_max = render_ms;
  result.bytes = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(p.out))
    if (e.is_regular_file()) result.bytes += e.file_size();
  result.total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace demoseg::sim
