#include "demoseg/segmentation/propagator.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include <pcl/point_types.h>

#include "demoseg/core/error.hpp"

namespace demoseg {

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }
}  // namespace

void PropagatorParams::setSeed(std::uint64_t seed) {
  wall.seed = seed;
  obstacles.seed = seed + 1;
  registration.seed = seed + 2;
}

PropagatorParams variantParams(const std::string& variant) {
  PropagatorParams p;
  if (variant == "sac-ia") {
    p.strategy = Strategy::Naive;
    p.aligner = "sac-ia-narf";
    p.feedback = true;
  } else if (variant == "odom-naive") {
    p.strategy = Strategy::Naive;
    p.feedback = true;
  } else if (variant == "odom-naive-nofeedback") {
    p.strategy = Strategy::Naive;
    p.feedback = false;
  } else if (variant == "odom-refined") {
    p.strategy = Strategy::Refined;
    p.feedback = false;
  } else {
    std::string known;
    for (const auto& v : variantNames()) known += (known.empty() ? "" : ", ") + v;
    throw ParameterError("unknown variant '" + variant + "' (known: " + known + ")");
  }
  return p;
}

std::vector<std::string> variantNames() { return {"sac-ia", "odom-naive", "odom-naive-nofeedback", "odom-refined"}; }

const char* toString(FrameStatus s) {
  switch (s) {
    case FrameStatus::Ok: return "ok";
    case FrameStatus::Feedback: return "feedback";
    case FrameStatus::Lost: return "lost";
    case FrameStatus::Degraded: return "degraded";
  }
  return "?";
}

struct Propagator::State {
  PropagatorParams p;
  std::unique_ptr<InitialAligner> aligner;
  std::unique_ptr<Refiner> refiner;
  std::size_t frames = 0;
  std::optional<ScanView> ref;
  std::size_t ref_index = 0;
  Pose ref_pose = Pose::Identity();  // T_0_ref
  Plane ref_plane;                   // in the reference camera
  WallRegion ref_region;             // in the reference camera
  std::vector<Obstacle> world;       // frame-0 coordinates
  // The last registered frame: its odometry and T_ref_last, from which the next guess is chained.
  Pose last_odometry = Pose::Identity();
  Pose last_T = Pose::Identity();
  double ref_blind = 0.0;            // blind fraction of the reference frame
  double prepare_ms = 0.0;
  ScanView spare;                    // buffers of the last non-reference frame, refilled by the depth path
};

Propagator::Propagator(PropagatorParams params) : s_(std::make_unique<State>()) {
  s_->p = std::move(params);
  if (s_->p.threads < 1) throw ParameterError("PropagatorParams: threads must be >= 1");
  if (s_->p.blind_window_px < 8) throw ParameterError("PropagatorParams: blind_window_px must be >= 8");
  if (!(s_->p.max_slide_m >= 0) || !std::isfinite(s_->p.max_slide_m))
    throw ParameterError("PropagatorParams: max_slide_m must be finite and >= 0 (0 disables the slide search)");
  if (s_->p.max_slide_m > 0 && (!(s_->p.slide_margin_m > 0) || !(s_->p.slide_explained > 0 && s_->p.slide_explained <= 1) ||
                                !(s_->p.slide_trigger_fraction >= 0) || !(s_->p.slide_min_m >= 0) ||
                                s_->p.max_slide_m < 0.04))
    throw ParameterError("PropagatorParams: the slide search needs max_slide_m >= 0.04 (two steps of its 2 cm grid), "
                         "slide_margin_m > 0, slide_explained in (0, 1], slide_trigger_fraction and slide_min_m >= 0");
  // Normals are computed only on the frames that become registration targets (ensureNormals below).
  s_->p.scan.compute_normals = false;
  s_->p.scan.threads = s_->p.classify.threads = s_->p.threads;
  s_->aligner = makeInitialAligner(s_->p.aligner, s_->p.registration);
  s_->refiner = makeRefiner(s_->p.refiner, s_->p.registration);
}
Propagator::~Propagator() = default;
Propagator::Propagator(Propagator&&) noexcept = default;
Propagator& Propagator::operator=(Propagator&&) noexcept = default;

void Propagator::reset() {
  PropagatorParams p = s_->p;
  *this = Propagator(p);
}
std::size_t Propagator::framesProcessed() const { return s_->frames; }
const PropagatorParams& Propagator::params() const { return s_->p; }
const std::vector<Obstacle>& Propagator::worldObstacles() const { return s_->world; }

template <typename PointT>
FrameResult Propagator::process(const pcl::PointCloud<PointT>& cloud, const CameraIntrinsics& camera,
                                const Pose& odometry, double timestamp) {
  const auto t0 = Clock::now();
  ScanView view = prepareScan(cloud, camera, s_->p.scan, odometry, timestamp);
  s_->prepare_ms = msSince(t0);
  return processView(view);
}

FrameResult Propagator::process(const DepthImage& depth, const CameraIntrinsics& camera, const Pose& odometry,
                                double timestamp) {
  const auto t0 = Clock::now();
  prepareScanInto(s_->spare, depth, camera, s_->p.scan, odometry, timestamp);
  s_->prepare_ms = msSince(t0);
  return processView(s_->spare);
}

FrameResult Propagator::process(ScanView view) { return processView(view); }

namespace {

void classifyAndFit(const ScanView& view, const Plane& plane, const WallRegion& region, const PropagatorParams& p,
                    FrameResult& r) {
  auto t = Clock::now();
  r.labels = classifyPoints(view, plane, &region, p.classify, p.registration.noise, &r.counts);
  r.stages_ms["classify"] += msSince(t);
  t = Clock::now();
  r.obstacles = fitObstacles(view, r.labels, p.obstacles, p.registration.noise);
  r.stages_ms["obstacles"] += msSince(t);
}

// Fraction of the image inside windows of `window` x `window` full-resolution pixels with (almost) no
// reading. A Kinect's projector shadows are at most f*b*(1/z_near - 1/z_far) wide (33 px for a brick hole at
// 0.85 m with the room 1.5 m behind), edge dropouts a few pixels: only an obstructed or failing sensor, or
// something closer than its minimum range, blanks a wider window. Computed on the level grid.
double blindFraction(const ScanView& view, int window_px) {
  const int W = view.level_width, H = view.level_height, s = view.level_scale;
  if (W <= 0 || H <= 0) return 0.0;
  const int win = std::max(2, window_px / s), step = std::max(1, win / 5);
  std::vector<int> integral(static_cast<std::size_t>(W + 1) * (H + 1), 0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
      integral[static_cast<std::size_t>(v + 1) * (W + 1) + u + 1] =
          ScanView::valid(view.level_points[static_cast<std::size_t>(v) * W + u]) +
          integral[static_cast<std::size_t>(v) * (W + 1) + u + 1] + integral[static_cast<std::size_t>(v + 1) * (W + 1) + u] -
          integral[static_cast<std::size_t>(v) * (W + 1) + u];
  auto count = [&](int u0, int v0) {
    const int u1 = u0 + win, v1 = v0 + win;
    return integral[static_cast<std::size_t>(v1) * (W + 1) + u1] - integral[static_cast<std::size_t>(v0) * (W + 1) + u1] -
           integral[static_cast<std::size_t>(v1) * (W + 1) + u0] + integral[static_cast<std::size_t>(v0) * (W + 1) + u0];
  };
  const int max_valid = win * win / 100;  // 1 %: the sensor's random dropouts leave 99 %
  std::vector<std::uint8_t> blind(static_cast<std::size_t>(W) * H, 0);
  for (int v0 = 0; v0 + win <= H; v0 += step)
    for (int u0 = 0; u0 + win <= W; u0 += step) {
      if (count(u0, v0) > max_valid) continue;
      for (int v = v0; v < v0 + win; ++v)
        std::fill_n(blind.begin() + static_cast<std::ptrdiff_t>(v) * W + u0, win, std::uint8_t{1});
    }
  std::size_t n = 0;
  for (auto b : blind) n += b;
  return static_cast<double>(n) / static_cast<double>(blind.size());
}

// Where a point in reference coordinates lands in the reference's image pyramid level, and whether it is in
// front of the reference surface there. Shared by the occluder test and the slide search so the two agree on
// what "in front" means: by more than `margin`, and by more than 6 sigma of both depths (the noise grows
// like z^2, so sigma(z) = k z^2 and no root per point).
struct RefProjection {
  const ScanView& ref;
  double fx, fy, cx, cy, k;
  RefProjection(const ScanView& r, const DepthNoiseModel& noise)
      : ref(r), fx(r.camera.fx / r.level_scale), fy(r.camera.fy / r.level_scale), cx(r.camera.cx / r.level_scale),
        cy(r.camera.cy / r.level_scale), k(noise.sigmaAt1m()) {}
  // The reference reading under p, or nullptr when p projects off the level or onto a hole.
  const Eigen::Vector3f* land(const Eigen::Vector3d& p) const {
    if (!(p.z() > 1e-3)) return nullptr;
    const int u = static_cast<int>(std::lround(fx * p.x() / p.z() + cx));
    const int v = static_cast<int>(std::lround(fy * p.y() / p.z() + cy));
    if (u < 0 || v < 0 || u >= ref.level_width || v >= ref.level_height) return nullptr;
    const Eigen::Vector3f& q = ref.level_points[static_cast<std::size_t>(v) * ref.level_width + u];
    return ScanView::valid(q) ? &q : nullptr;
  }
  bool inFront(const Eigen::Vector3d& p, const Eigen::Vector3f& q, double margin) const {
    const double qz = q.z();
    return p.z() < qz - std::max(margin, 6.0 * k * std::hypot(p.z() * p.z(), qz * qz));
  }
};

// Of this frame's samples that land on reference readings (by T_ref_frame), the fraction in front of the
// reference surface.
double occludedFraction(const ScanView& view, const ScanView& ref, const Pose& T, double margin,
                        const DepthNoiseModel& noise) {
  const RefProjection proj(ref, noise);
  std::size_t seen = 0, front = 0;
  for (const Eigen::Vector3f& x : view.samples) {
    const Eigen::Vector3d p = T * x.cast<double>();
    const Eigen::Vector3f* q = proj.land(p);
    if (!q) continue;
    ++seen;
    front += proj.inFront(p, *q, margin);
  }
  return seen ? static_cast<double>(front) / static_cast<double>(seen) : 0.0;
}

// Counts, over `pts` (a frame's samples in reference coordinates, moved by `shift`), those that land on
// reference readings and those of them in front of the reference surface.
// With `was_front` (each point's verdict at no shift), a point that was in front and now lands on no
// reading still counts as in front: sliding the foreground off the reference explains nothing.
struct FrontCount {
  std::size_t seen = 0, front = 0;
  double fraction() const { return seen ? static_cast<double>(front) / static_cast<double>(seen) : 0.0; }
};
FrontCount countFront(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& shift, const RefProjection& proj,
                      double margin, const std::vector<std::uint8_t>* was_front,
                      std::vector<std::uint8_t>* is_front = nullptr) {
  FrontCount c;
  if (is_front) is_front->assign(pts.size(), 0);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d p = pts[i] + shift;
    const Eigen::Vector3f* q = proj.land(p);
    if (!q) {
      if (was_front && (*was_front)[i]) ++c.front, ++c.seen;
      continue;
    }
    ++c.seen;
    const bool f = proj.inFront(p, *q, margin);
    c.front += f;
    if (is_front) (*is_front)[i] = f;
  }
  return c;
}

// On a planar wall the registration cannot see a slide within the wall's plane: an odometry jump, freeze or
// slip along the wall goes straight into the pose (and into where the world model's obstacles are drawn),
// while the plane stays right. What does see it is the foreground: demolition only ever takes surface away,
// so a registered frame has (almost) no point in front of the reference surface, unless it is misplaced
// along the wall and its tubes, edges and bricks land where the reference saw wall or holes. This searches
// the in-plane shift that puts the fewest of this frame's samples in front of the reference (coarse to fine,
// ties to the smallest shift) and returns it when it explains most of them.
struct SlideResult {
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();  // in reference coordinates, within the wall's plane
  double before = 0.0, after = 0.0;                 // fraction of the seen samples in front
};
std::optional<SlideResult> slideAlongWall(const ScanView& view, const ScanView& ref, const Pose& T, const Plane& ref_plane,
                                          const PropagatorParams& p) {
  if (!(p.max_slide_m > 0)) return std::nullopt;
  const RefProjection proj(ref, p.registration.noise);
  // A uniform subsample keeps a search to ~2 M projections (a few ms), run only on a trigger.
  const std::size_t stride = std::max<std::size_t>(1, view.samples.size() / 3000);
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(view.samples.size() / stride + 1);
  for (std::size_t i = 0; i < view.samples.size(); i += stride) pts.push_back(T * view.samples[i].cast<double>());
  std::vector<std::uint8_t> front0;
  const FrontCount c0 = countFront(pts, Eigen::Vector3d::Zero(), proj, p.slide_margin_m, nullptr, &front0);
  if (c0.seen == 0 || c0.fraction() <= p.slide_trigger_fraction || c0.front < p.slide_min_samples) return std::nullopt;
  const Eigen::Vector3d n = ref_plane.normal();
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX() - n * n.x();
  if (e1.norm() < 0.1) e1 = Eigen::Vector3d::UnitY() - n * n.y();
  e1.normalize();
  const Eigen::Vector3d e2 = n.cross(e1);
  // Coarse level: every shift on a 2 cm grid. Walls are periodic (bricks, courses, tubes at regular
  // spacing), so a far shift can fit as well as the true one; a fault that slid the pose a little is far
  // more likely than one that slid it by a brick's length, so the smallest shift within a quarter of the
  // best one's gain is taken, and refined locally.
  struct Cand { Eigen::Vector2d d; double frac; };
  std::vector<Cand> coarse;
  const double step0 = 0.02;
  const int m0 = static_cast<int>(std::floor(p.max_slide_m / step0 + 1e-9));
  double best_frac = c0.fraction();
  for (int i = -m0; i <= m0; ++i)
    for (int j = -m0; j <= m0; ++j) {
      const Eigen::Vector2d d = step0 * Eigen::Vector2d(i, j);
      const FrontCount c = countFront(pts, d.x() * e1 + d.y() * e2, proj, p.slide_margin_m, &front0);
      if (c.seen < c0.seen / 2) continue;  // slid mostly off the reference: no evidence either way
      coarse.push_back({d, c.fraction()});
      best_frac = std::min(best_frac, c.fraction());
    }
  const double good_enough = best_frac + 0.25 * (c0.fraction() - best_frac);
  Eigen::Vector2d best(0, 0);
  double best_norm = 1e9, chosen_frac = c0.fraction();
  for (const Cand& c : coarse)
    if (c.frac <= good_enough && c.d.norm() < best_norm - 1e-9) best = c.d, best_norm = c.d.norm(), chosen_frac = c.frac;
  best_frac = chosen_frac;
  struct Level { double step, half; };
  for (const Level& L : {Level{0.005, 0.015}, Level{0.002, 0.004}}) {
    const Eigen::Vector2d centre = best;
    const int m = static_cast<int>(std::floor(L.half / L.step + 1e-9));
    for (int i = -m; i <= m; ++i)
      for (int j = -m; j <= m; ++j) {
        const Eigen::Vector2d d = centre + L.step * Eigen::Vector2d(i, j);
        const FrontCount c = countFront(pts, d.x() * e1 + d.y() * e2, proj, p.slide_margin_m, &front0);
        if (c.seen < c0.seen / 2) continue;
        if (c.fraction() < best_frac - 1e-12 ||
            (c.fraction() <= best_frac + 1e-12 && d.norm() < best.norm() - 1e-9)) {
          best_frac = c.fraction();
          best = d;
        }
      }
  }
  // A minimum on the search's rim is not bracketed: the slide is larger than allowed or the foreground is
  // something else (a person, a shaken frame), and nothing is moved.
  const double rim = (m0 - 1) * step0 + 1e-9;
  if (best.cwiseAbs().maxCoeff() > rim) return std::nullopt;
  if (best.norm() < p.slide_min_m || best_frac > p.slide_explained * c0.fraction()) return std::nullopt;
  SlideResult r;
  r.shift = best.x() * e1 + best.y() * e2;
  r.before = c0.fraction();
  r.after = best_frac;
  return r;
}

}  // namespace

std::vector<Eigen::Vector3d> wallSurface(const ScanView& view, const Plane& plane, const ClassifyParams& cp,
                                         const DepthNoiseModel& noise, const Pose& T, int step) {
  if (step < 1) throw ParameterError("wallSurface: step must be >= 1");
  std::vector<Eigen::Vector3d> out;
  for (int v = 0; v < view.height(); v += step)
    for (int u = 0; u < view.width(); u += step) {
      const Eigen::Vector3f& p = view.points[static_cast<std::size_t>(v) * view.width() + u];
      if (!ScanView::valid(p)) continue;
      const Eigen::Vector3d x = p.cast<double>();
      const double h = plane.signedDistance(x);
      if (std::abs(h) < obstacleMargin(x.z(), cp, noise)) out.push_back(T * x);
    }
  return out;
}

FrameResult Propagator::processView(ScanView& view) {
  State& s = *s_;
  const PropagatorParams& p = s.p;
  const auto t0 = Clock::now();
  FrameResult r;
  r.index = s.frames;
  r.stages_ms["prepare"] = s.prepare_ms;
  s.prepare_ms = 0.0;

  if (s.frames == 0) {
    if (view.valid_count < p.min_valid_points) {
      throw DataError("first frame: only " + std::to_string(view.valid_count) + " valid depth readings (need " +
                      std::to_string(p.min_valid_points) + " to find the wall)");
    }
    auto t = Clock::now();
    const WallPlaneResult wall = detectWallPlane(view, p.wall, p.registration.noise);
    r.stages_ms["plane"] = msSince(t);
    r.plane = wall.plane;
    classifyAndFit(view, r.plane, wall.region, p, r);
    s.world = r.obstacles;
    s.ref_plane = r.plane;
    s.ref_region = wall.region;
    s.ref_pose = Pose::Identity();
    s.ref_index = 0;
    s.last_odometry = view.odometry;
    s.last_T = Pose::Identity();
    s.ref_blind = blindFraction(view, p.blind_window_px);
    ensureNormals(view, p.scan);
    // A copy, not a move: the view may be the depth path's buffer, which then stays allocated and warm for
    // frame 1 (first-touch page faults of fresh buffers cost ~15 ms on this class of machine).
    s.ref = view;
    s.refiner->setTarget(*s.ref);
    s.frames = 1;
    r.time_ms = msSince(t0) + r.stages_ms["prepare"];
    return r;
  }

  const std::size_t k = s.frames++;
  const ScanView& ref = *s.ref;
  r.reference_index = s.ref_index;
  // Best guess without registration: the last registered frame moved by the odometry since then (or, without
  // chaining, the odometry all the way from the reference).
  const Pose odom_step = p.chain_odometry ? s.last_odometry.inverse() * view.odometry : ref.odometry.inverse() * view.odometry;
  const Pose odom_guess = p.chain_odometry ? s.last_T * odom_step : odom_step;
  Pose T = odom_guess;
  bool lost = false;
  std::string degraded;  // why the frame is degraded, if it is
  if (view.valid_count < p.min_valid_points) {
    lost = true;
    r.message = "only " + std::to_string(view.valid_count) + " valid depth readings (need " +
                std::to_string(p.min_valid_points) + ")";
  } else {
    auto t = Clock::now();
    AlignResult init = s.aligner->align(view, ref);
    if (init.ok && s.aligner->usesOdometry()) init.T_target_source = odom_guess;
    r.stages_ms["align"] = msSince(t);
    if (!init.ok) {
      lost = true;
      r.message = "initial alignment failed: " + init.message;
    } else {
      r.initial_guess = init.T_target_source;
      t = Clock::now();
      std::optional<PosePrior> prior;
      if (s.aligner->usesOdometry()) {
        // The odometry's uncertainty grows with the distance it measured: the step since the last frame.
        prior = odometryPrior(odom_step, p.registration);
        prior->mean = init.T_target_source;
      }
      const RefineResult ref_res = s.refiner->refine(view, ref, init.T_target_source, prior ? &*prior : nullptr);
      r.stages_ms["refine"] = msSince(t);
      r.fitness_m = ref_res.rmse_m;
      r.icp_iterations = ref_res.iterations;
      r.inlier_fraction = ref_res.inlier_fraction;
      r.overlap_fraction = ref_res.overlap_fraction;
      const Pose corr = init.T_target_source.inverse() * ref_res.T_target_source;
      const double corr_m = corr.translation().norm();
      const double corr_deg = Eigen::AngleAxisd(corr.linear()).angle() * 180.0 / M_PI;
      if (!ref_res.T_target_source.matrix().allFinite()) {
        lost = true;
        r.message = "registration diverged (non-finite transform)";
      } else if (ref_res.overlap_fraction < p.min_overlap_fraction) {
        lost = true;
        r.message = "the reference frame " + std::to_string(s.ref_index) + " no longer overlaps: " +
                    std::to_string(static_cast<int>(100 * ref_res.overlap_fraction)) + " % of the samples see it (need " +
                    std::to_string(static_cast<int>(100 * p.min_overlap_fraction)) + " %)";
      } else if (ref_res.inlier_fraction < p.min_inlier_fraction || ref_res.inliers < p.min_inliers) {
        lost = true;
        r.message = "registration fitness too low: " + std::to_string(ref_res.inliers) + " inliers, " +
                    std::to_string(static_cast<int>(100 * ref_res.inlier_fraction)) + " % (need " +
                    std::to_string(p.min_inliers) + " and " + std::to_string(static_cast<int>(100 * p.min_inlier_fraction)) + " %)";
      } else if (corr_m > p.max_correction_m || corr_deg > p.max_correction_deg) {
        lost = true;
        r.message = "registration diverged: it moved the initial guess by " + std::to_string(corr_m) + " m, " +
                    std::to_string(corr_deg) + " deg";
      } else {
        T = ref_res.T_target_source;
        if (prior) {
          const RegistrationParams& rp = p.registration;
          const double dist = odom_step.translation().norm();
          const double st = rp.odom_translation_sigma_min_m + rp.odom_translation_sigma_per_m * dist;
          const double sr = rp.odom_rotation_sigma_min_rad + rp.odom_rotation_sigma_per_m * dist;
          const double dt = (T.translation() - init.T_target_source.translation()).norm();
          const double dr = Eigen::AngleAxisd(T.linear() * init.T_target_source.linear().transpose()).angle();
          r.odometry_sigmas = std::max(dt / st, dr / sr);
          if (p.max_odometry_sigmas > 0 && r.odometry_sigmas > p.max_odometry_sigmas)
            degraded = "the odometry disagrees with the registration by " + std::to_string(dt * 1000) + " mm, " +
                       std::to_string(dr * 180 / M_PI) + " deg (" + std::to_string(r.odometry_sigmas) +
                       " sigma): an odometry fault, or the camera moved on its mount";
        }
        // Only on an otherwise sound frame: a frame the odometry check already flags (a shaken camera, a
        // heading jump) is distorted or about to be corrected, and its foreground fits periodic structure
        // at false shifts; the next frame, chained from it, shows any slide that is left.
        const auto ts = Clock::now();
        const auto slide = degraded.empty() ? slideAlongWall(view, ref, T, s.ref_plane, p) : std::nullopt;
        r.stages_ms["slide"] = msSince(ts);
        if (slide) {
          Pose shift = Pose::Identity();
          shift.translation() = slide->shift;
          T = shift * T;
          char buf[200];
          std::snprintf(buf, sizeof buf,
                        "the pose slid %.0f mm along the wall, which a plane cannot show: re-localised on the "
                        "foreground (%.1f %% -> %.1f %% of the view in front of the wall); an odometry fault",
                        slide->shift.norm() * 1000, 100 * slide->before, 100 * slide->after);
          r.slide_m = slide->shift.norm();
          degraded = buf;
        }
        r.blind_fraction = std::max(0.0, blindFraction(view, p.blind_window_px) - s.ref_blind);
        if (degraded.empty() && r.blind_fraction > p.max_blind_fraction)
          degraded = std::to_string(static_cast<int>(std::round(100 * r.blind_fraction))) +
                     " % of the image is blind (no readings in patches wider than a shadow): the sensor is obstructed "
                     "or something is closer than its range";
        r.occluded_fraction = occludedFraction(view, ref, T, p.occluder_margin_m, p.registration.noise);
        if (degraded.empty() && r.occluded_fraction > p.max_occluded_fraction)
          degraded = std::to_string(static_cast<int>(std::round(100 * r.occluded_fraction))) +
                     " % of the view is something new in front of the wall (a person?)";
      }
    }
  }
  r.registration = T;
  r.pose = s.ref_pose * T;
  const Pose T_k_ref = T.inverse();
  r.plane = s.ref_plane.transformed(T_k_ref);
  WallRegion region = s.ref_region.transformed(T_k_ref);
  // Grow the region with this frame's on-plane points before classifying, so the wall coming into view at
  // the image border is already wall in this frame (not only from the next one on).
  const std::vector<Eigen::Vector3d> on_plane = wallSurface(view, r.plane, p.classify, p.registration.noise, Pose::Identity());
  // Only points beyond the region by more than their own noise (3 sigma, at least 5 mm) grow it: otherwise
  // the hull creeps outward by noise at the wall's edges every frame, and every change of the polygon makes
  // the classifier rebuild its distance field (8 M instructions a frame on mockup30).
  std::vector<Eigen::Vector3d> growth;
  for (const auto& x : on_plane) {
    const double tol = std::max(0.005, 3.0 * p.registration.noise.sigma(x.z()));
    if (!region.contains(region.frame.to2d(x), tol)) growth.push_back(x);
  }
  if (!lost && degraded.empty() && !growth.empty()) region.grow(growth);
  classifyAndFit(view, r.plane, region, p, r);

  // Match this frame's cylinders to the world model's (obstacles never move).
  auto t = Clock::now();
  std::vector<Cylinder> matched;
  for (const Obstacle& o : r.obstacles) {
    if (o.type != Obstacle::Type::Cylinder) continue;
    const Cylinder c0 = o.cylinder.transformed(r.pose);
    for (const Obstacle& w : s.world)
      if (w.type == Obstacle::Type::Cylinder && sameCylinder(c0, w.cylinder, p.feedback_params)) {
        matched.push_back(o.cylinder);
        break;
      }
  }
  r.matched_obstacles = matched.size();
  if (!lost && degraded.empty() && p.feedback && static_cast<int>(matched.size()) >= p.feedback_params.min_obstacles) {
    const auto fb = planeFromContactLines(matched, r.plane, p.feedback_params.min_spread_m);
    if (fb) {
      const double ang = planeAngle(*fb, r.plane) * 180.0 / M_PI;
      // Offset measured where the wall is: at the region's origin.
      const double off = std::abs(fb->signedDistance(region.frame.origin));
      if (ang <= p.feedback_params.max_angle_deg && off <= p.feedback_params.max_offset_m) {
        r.plane = *fb;
        r.status = FrameStatus::Feedback;
        r.message = std::to_string(matched.size()) + " obstacles matched; plane reset by " + std::to_string(ang) +
                    " deg, " + std::to_string(off * 1000) + " mm";
        classifyAndFit(view, r.plane, region, p, r);
      } else {
        r.message = "feedback plane rejected (" + std::to_string(ang) + " deg, " + std::to_string(off * 1000) +
                    " mm from the propagated one)";
      }
    }
  }
  r.stages_ms["feedback"] = msSince(t);

  if (lost) {
    r.status = FrameStatus::Lost;
  } else if (!degraded.empty()) {
    // Registered, but not trusted enough to become a reference or to grow the wall region; the next guess
    // chains from it (its registration is the best estimate of where the camera is).
    r.status = FrameStatus::Degraded;
    r.message = degraded;
    s.last_odometry = view.odometry;
    s.last_T = T;
  } else {
    s.last_odometry = view.odometry;
    s.last_T = T;
    if (p.strategy == Strategy::Naive) {
      s.last_T = Pose::Identity();
      s.ref_plane = r.plane;
      s.ref_region = region;
      s.ref_pose = r.pose;
      s.ref_index = k;
      s.ref_blind = blindFraction(view, p.blind_window_px);
      ensureNormals(view, p.scan);
      std::swap(*s.ref, view);  // the old reference's buffers are reused for the next frame
      s.refiner->setTarget(*s.ref);
    } else {
      std::vector<Eigen::Vector3d> in_ref;
      in_ref.reserve(growth.size());
      for (const auto& x : growth) in_ref.push_back(T * x);
      if (!in_ref.empty()) s.ref_region.grow(in_ref);
    }
  }
  r.time_ms = msSince(t0) + r.stages_ms["prepare"];
  return r;
}

template <typename PointT>
FrameResult segmentSingle(const pcl::PointCloud<PointT>& cloud, const CameraIntrinsics& camera,
                          const PropagatorParams& params) {
  Propagator prop(params);
  return prop.process(cloud, camera);
}

template FrameResult Propagator::process<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>&, const CameraIntrinsics&,
                                                        const Pose&, double);
template FrameResult Propagator::process<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>&,
                                                           const CameraIntrinsics&, const Pose&, double);
template FrameResult segmentSingle<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>&, const CameraIntrinsics&,
                                                  const PropagatorParams&);
template FrameResult segmentSingle<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>&, const CameraIntrinsics&,
                                                     const PropagatorParams&);

}  // namespace demoseg
