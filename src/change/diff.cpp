// The superficial and volumetric diff (docs/change.md explains every step and its physics).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "demoseg/change/diff.hpp"
#include "demoseg/change/hull_volume.hpp"
#include "demoseg/core/error.hpp"
#include "depth_buffer.hpp"
#include "flat_map.hpp"

namespace demoseg::change {

HullMode parseHullMode(const std::string& text, const std::string& where) {
  if (text == "none") return HullMode::None;
  if (text == "convex") return HullMode::Convex;
  if (text == "concave") return HullMode::Concave;
  if (text == "both") return HullMode::Both;
  throw ParameterError(where + ": hull mode '" + text + "' is not one of none, convex, concave, both");
}

const char* toString(HullMode mode) {
  switch (mode) {
    case HullMode::None: return "none";
    case HullMode::Convex: return "convex";
    case HullMode::Concave: return "concave";
    case HullMode::Both: return "both";
  }
  return "?";
}

const char* toString(Relevel r) {
  switch (r) {
    case Relevel::Off: return "off";
    case Relevel::Plane: return "plane";
    case Relevel::Offset: return "offset";
    case Relevel::TooSmall: return "ring_too_small";
    case Relevel::Rejected: return "rejected";
  }
  return "?";
}

const char* toString(DiffResult::Status s) { return s == DiffResult::Status::Ok ? "ok" : "no_change"; }

void DiffParams::validate(const std::string& where) const {
  auto fail = [&](const std::string& name, double value, const std::string& why) {
    std::ostringstream s;
    s << where << ": " << name << " = " << value << " is out of range: " << why;
    throw ParameterError(s.str());
  };
  if (!(std::isfinite(voxel_m) && voxel_m > 0)) fail("voxel_m", voxel_m, "the voxel size must be > 0 m");
  if (voxel_m < 1e-4) fail("voxel_m", voxel_m, "leaves under 0.1 mm are far below any depth sensor's resolution");
  if (min_region_voxels < 2) fail("min_region_voxels", min_region_voxels, "must be >= 2 (isolated voxels are noise)");
  if (!(std::isfinite(noise_coeff_per_m) && noise_coeff_per_m >= 0)) fail("noise_coeff_per_m", noise_coeff_per_m, "must be >= 0");
  if (!(std::isfinite(noise_sigmas) && noise_sigmas > 0)) fail("noise_sigmas", noise_sigmas, "must be > 0");
  if (!(std::isfinite(max_depth_m) && max_depth_m > 0)) fail("max_depth_m", max_depth_m, "must be > 0 m");
  if (!(std::isfinite(edge_dropout) && edge_dropout >= 0 && edge_dropout < 1))
    fail("edge_dropout", edge_dropout, "a probability in [0, 1)");
  if (!std::isfinite(projector_baseline_m)) fail("projector_baseline_m", projector_baseline_m, "must be finite (0 disables)");
  if (!(std::isfinite(max_fill_gap_m) && max_fill_gap_m >= 0)) fail("max_fill_gap_m", max_fill_gap_m, "must be >= 0 m");
  if (!(std::isfinite(cell_25d_m) && cell_25d_m > 0)) fail("cell_25d_m", cell_25d_m, "the 2.5D cell must be > 0 m");
  if (min_relevel_cells < 3) fail("min_relevel_cells", min_relevel_cells, "must be >= 3 (a plane has 3 parameters)");
  if (relevel_ring_cells < 1) fail("relevel_ring_cells", relevel_ring_cells, "must be >= 1 cell");
  if (alpha_m2 && !(std::isfinite(*alpha_m2) && *alpha_m2 > 0))
    fail("alpha_m2", *alpha_m2, "alpha is a squared radius and must be > 0 m^2 (leave it empty for automatic)");
  if (max_hull_points < 100) fail("max_hull_points", static_cast<double>(max_hull_points), "must be >= 100");
  if (max_alpha_points < 100) fail("max_alpha_points", static_cast<double>(max_alpha_points), "must be >= 100");
  if (!(std::isfinite(completion_strip_m) && completion_strip_m > 0))
    fail("completion_strip_m", completion_strip_m, "the completion strip must be > 0 m wide");
  if (!(std::isfinite(completion_min_visible) && completion_min_visible > 0 && completion_min_visible <= 1))
    fail("completion_min_visible", completion_min_visible, "a fraction of the strip's course area in (0, 1]");
}

PlaneBasis::PlaneBasis(const Plane& plane) {
  normal = plane.normal();
  origin = plane.project(Eigen::Vector3d::Zero());
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - normal.x() * normal;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - normal.y() * normal;  // plane facing sideways
  e1 = x.normalized();
  e2 = e1.cross(normal);
}

ChangeDetector::ChangeDetector(DiffParams params) : params_(std::move(params)) { params_.validate("ChangeDetector"); }

namespace {

using Clock = std::chrono::steady_clock;
using detail::CellKey;
using detail::FlatIndex;
using detail::Visibility;
using detail::VoxelKey;

double msSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }
// One test instead of three (5 % of the diff's instructions went to this): the sum is finite only if every
// coordinate is, or it overflows (|x| > 1e38 m: no sensor reading either, and now rejected as such).
bool finite(const Eigen::Vector3f& p) { return std::isfinite(p.x() + p.y() + p.z()); }

// The leaf grid of an octomap::OcTree of leaf size `size`, to the bit: OctoMap's coordToKey computes
// floor(coordinate * (1.0 / resolution)) in double from its float coordinates, and so does this.
struct Grid {
  double inv;
  explicit Grid(double size) : inv(1.0 / size) {}
  std::uint64_t key(const Eigen::Vector3f& p) const {
    return VoxelKey::pack(static_cast<std::int64_t>(std::floor(inv * p.x())), static_cast<std::int64_t>(std::floor(inv * p.y())),
                          static_cast<std::int64_t>(std::floor(inv * p.z())));
  }
};

// A rigid transform applied as R p + t: Eigen's Isometry3f product went through an out-of-line call per
// point (callgrind: 3 % of the diff on 2 x 307k points); this one inlines.
struct Rigid {
  Eigen::Matrix3f R;
  Eigen::Vector3f t;
  explicit Rigid(const Eigen::Isometry3f& T) : R(T.linear()), t(T.translation()) {}
  // Spelled out: as R * p + t Eigen emitted an out-of-line assignment loop as well.
  [[gnu::always_inline]] Eigen::Vector3f operator*(const Eigen::Vector3f& p) const {
    return {R(0, 0) * p.x() + R(0, 1) * p.y() + R(0, 2) * p.z() + t.x(),
            R(1, 0) * p.x() + R(1, 1) * p.y() + R(1, 2) * p.z() + t.y(),
            R(2, 0) * p.x() + R(2, 1) * p.y() + R(2, 2) * p.z() + t.z()};
  }
  const Eigen::Matrix3f& linear() const { return R; }
};

struct PlaneGrid {
  PlaneBasis basis;
  double size;
  PlaneGrid(const Plane& plane, double s) : basis(plane), size(s) {}
  std::uint64_t key(const Eigen::Vector3f& p) const {
    const Eigen::Vector2d st = basis.coords(p.cast<double>());
    return CellKey::pack(static_cast<std::int64_t>(std::floor(st.x() / size)), static_cast<std::int64_t>(std::floor(st.y() / size)));
  }
  Eigen::Vector3d center(std::uint64_t key) const {
    std::int64_t i, j;
    CellKey::unpack(key, i, j);
    return basis.point((static_cast<double>(i) + 0.5) * size, (static_cast<double>(j) + 0.5) * size);
  }
};

std::vector<Eigen::Vector3f> toCommon(const Scan& scan) {
  const Eigen::Isometry3f T = scan.T_common_sensor.cast<float>();
  std::vector<Eigen::Vector3f> out(scan.points.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = finite(scan.points[i]) ? T * scan.points[i] : scan.points[i];
  return out;
}

// Image tiles (16 x 16 px) near marked pixels, dilated by one tile: a leaf of 1 cm spans about 6 px at
// 1 m, so any point sharing a leaf with a marked point lies in a marked tile or next to one. An empty mask
// (unorganized scan, where an index is not a pixel) says "near" everywhere.
class TileMask {
 public:
  TileMask() = default;
  template <typename Fill>
  TileMask(int width, int height, Fill&& fill, int dilate_tiles = 1)
      : w_(width), h_(height), tw_((width + kTile - 1) / kTile), th_((height + kTile - 1) / kTile) {
    std::vector<char> raw(static_cast<std::size_t>(tw_) * th_, 0);
    fill([&](int px) { raw[static_cast<std::size_t>((px / w_) / kTile * tw_ + (px % w_) / kTile)] = 1; });
    tiles_.assign(raw.size(), 0);
    for (int ty = 0; ty < th_; ++ty)
      for (int tx = 0; tx < tw_; ++tx)
        if (raw[static_cast<std::size_t>(ty * tw_ + tx)])
          for (int dy = -dilate_tiles; dy <= dilate_tiles; ++dy)
            for (int dx = -dilate_tiles; dx <= dilate_tiles; ++dx) {
              const int x = tx + dx, y = ty + dy;
              if (x >= 0 && y >= 0 && x < tw_ && y < th_) tiles_[static_cast<std::size_t>(y * tw_ + x)] = 1;
            }
  }
  static constexpr int kTile = 16;
  bool near(int px) const {
    return tiles_.empty() || tiles_[static_cast<std::size_t>((px / w_) / kTile * tw_ + (px % w_) / kTile)];
  }
  // Calls f(px) for every pixel of the n-pixel image near a mark, in increasing px order (as a loop over
  // px testing near() would), visiting only the marked tiles' rows and columns: the marks cover a few
  // percent of a frame, and near() cost two integer divisions per pixel (8 % of the diff). An empty
  // mask, or an image that is not the mask's, visits every pixel.
  template <typename F>
  void forEachNear(std::size_t n, F&& f) const {
    if (tiles_.empty() || n != static_cast<std::size_t>(w_) * h_) {
      for (std::size_t px = 0; px < n; ++px) f(px);
      return;
    }
    for (int ty = 0; ty < th_; ++ty) {
      const char* row = &tiles_[static_cast<std::size_t>(ty) * tw_];
      if (std::find(row, row + tw_, 1) == row + tw_) continue;
      for (int v = ty * kTile; v < std::min(h_, (ty + 1) * kTile); ++v)
        for (int tx = 0; tx < tw_; ++tx) {
          if (!row[tx]) continue;
          const std::size_t base = static_cast<std::size_t>(v) * w_;
          for (int u = tx * kTile; u < std::min(w_, (tx + 1) * kTile); ++u) f(base + u);
        }
    }
  }

 private:
  int w_ = 1, h_ = 0, tw_ = 0, th_ = 0;
  std::vector<char> tiles_;
};

std::size_t countFinite(const Scan& s) {
  std::size_t n = 0;
  for (const auto& p : s.points) n += finite(p);
  return n;
}

// One voxel of the candidate set (leaves that hold at least one seen-through before point).
struct VoxelStat {
  std::uint32_t removed = 0;   // before points seen through
  std::uint32_t kept = 0;      // before points confirmed by the after surface
  std::uint32_t judged = 0;    // before points with any verdict (kept, seen through, shadow inference)
  float evidence = 0.0f;       // sum of the judged points' removal weights
  bool after_occupied = false;
  bool core = false;           // occupied before, free after: the octree XOR (before side) after the vote
  bool grow = false;           // mostly removed by the evidence, free after: may extend a region
  bool supported = false;      // holds an evidence pixel with evidence beside it in the image
  int region = -1;             // core or grown member of this region
};

struct CellStat {
  std::uint32_t observed = 0, removed = 0;  // judged points; points of a region
  double removed_w = 0.0;                   // their removal evidence
  double removed_a = 0.0;                   // evidence-weighted pixel footprints on the plane (m^2)
  double removed_a_off = 0.0;               // the same for points off the plane (orthogonally projected)
  int region = -1;
  Eigen::Vector3d removed_sum = Eigen::Vector3d::Zero();
};

struct Cell25 {
  double hb = 0, ha = 0;
  std::uint32_t nb = 0, na = 0;
  std::uint32_t changed = 0;  // before points seen through or hidden in the after frame (not unchanged wall)
  int region = -1;
};

// Re-levelling of one region: the after heights are corrected by c(s, t) = a + b (s - s0) + c (t - t0) in
// plane coordinates, fitted to the ring's height differences (before minus after, zero on intact wall).
struct Level {
  double a = 0, b = 0, c = 0, s0 = 0, t0 = 0;
  double at(double s, double t) const { return a + b * (s - s0) + c * (t - t0); }
};

// Robust fit of `level` to ring samples (s, t, dh): a median offset, then least-squares planes (or offsets)
// refitted twice without the samples beyond 3 robust sigmas (MAD) of the last fit. Returns the inliers.
std::size_t fitLevel(const std::vector<Eigen::Vector3d>& ring, bool tilt, double s0, double t0, Level& level,
                     double& rms) {
  level = Level{};
  level.s0 = s0, level.t0 = t0;
  std::vector<double> res(ring.size());
  auto medianOf = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::vector<double> dh(ring.size());
  for (std::size_t k = 0; k < ring.size(); ++k) dh[k] = ring[k].z();
  level.a = medianOf(dh);
  std::size_t inliers = ring.size();
  for (int pass = 0; pass < 3; ++pass) {
    for (std::size_t k = 0; k < ring.size(); ++k) res[k] = std::abs(ring[k].z() - level.at(ring[k].x(), ring[k].y()));
    const double sigma = 1.4826 * medianOf(res);
    const double cut = std::max(3.0 * sigma, 1e-5);
    Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Atb = Eigen::Vector3d::Zero();
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t k = 0; k < ring.size(); ++k) {
      if (res[k] > cut) continue;
      const Eigen::Vector3d x(1.0, ring[k].x() - s0, ring[k].y() - t0);
      AtA += x * x.transpose();
      Atb += x * ring[k].z();
      sum += ring[k].z();
      ++n;
    }
    if (n < 3) break;
    inliers = n;
    if (tilt) {
      const Eigen::Vector3d sol = AtA.ldlt().solve(Atb);
      if (!sol.allFinite()) tilt = false;
      else level.a = sol[0], level.b = sol[1], level.c = sol[2];
    }
    if (!tilt) level.a = sum / static_cast<double>(n), level.b = level.c = 0;
  }
  double ss = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < ring.size(); ++k) res[k] = ring[k].z() - level.at(ring[k].x(), ring[k].y());
  std::vector<double> absres(res.size());
  for (std::size_t k = 0; k < res.size(); ++k) absres[k] = std::abs(res[k]);
  const double cut = std::max(3.0 * 1.4826 * medianOf(absres), 1e-5);
  for (double r : res)
    if (std::abs(r) <= cut) ss += r * r, ++n;
  rms = n ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
  return inliers;
}

// Subsample for the hulls, when a region has more points than the cap: first point per cubic cell, doubling
// the cell from a quarter voxel until the cap holds. First-in-order keeps it deterministic; a fine start cell
// keeps the rim (which sets the hull) to within a few millimetres.
std::vector<Eigen::Vector3d> capPoints(const std::vector<Eigen::Vector3f>& pts, std::size_t cap, double voxel) {
  std::vector<Eigen::Vector3d> out;
  if (pts.size() <= cap) {
    out.reserve(pts.size());
    for (const auto& p : pts) out.push_back(p.cast<double>());
    return out;
  }
  for (double s = 0.25 * voxel;; s *= 2.0) {
    const Grid g(s);
    FlatIndex seen(pts.size());
    out.clear();
    for (const auto& p : pts) {
      const std::size_t before = seen.size();
      seen.insert(g.key(p));
      if (seen.size() != before) out.push_back(p.cast<double>());
    }
    if (out.size() <= cap) return out;
  }
}

// Denoising of one surface sheet for the hulls. A hull is set by its extreme points, so raw Kinect noise
// (+-3 sigma = +-4 mm at 1 m) would inflate a 3.5 cm deep pocket's hull by about 20 %. Each point's height
// along the plane normal is replaced by a least-squares plane fitted over the 3 x 3 leaf cells around it
// (~300 pixels at 1 m, residual noise ~0.1 sigma); lateral positions, which set the rim, are untouched.
// Points farther than max(5 sigma, half a leaf) from the fit are not noise (side walls of a pocket, steps)
// and are left as measured.
std::vector<Eigen::Vector3d> smoothSheet(const std::vector<Eigen::Vector3f>& pts, const PlaneBasis& basis,
                                         double cell, double noise_coeff) {
  struct Moments {
    double n = 0, s = 0, t = 0, h = 0, ss = 0, st = 0, tt = 0, sh = 0, th = 0;
    void add(const Eigen::Vector3d& p) {
      n += 1, s += p.x(), t += p.y(), h += p.z(), ss += p.x() * p.x(), st += p.x() * p.y(), tt += p.y() * p.y();
      sh += p.x() * p.z(), th += p.y() * p.z();
    }
    void add(const Moments& a) {
      n += a.n, s += a.s, t += a.t, h += a.h, ss += a.ss, st += a.st, tt += a.tt, sh += a.sh, th += a.th;
    }
  };
  struct Fit {
    bool ok = false;
    Eigen::Vector2d mu = Eigen::Vector2d::Zero();
    Eigen::Vector3d c = Eigen::Vector3d::Zero();  // h = c0 + c1 (s - mu_s) + c2 (t - mu_t)
    double at(const Eigen::Vector3d& p) const { return c.x() + c.y() * (p.x() - mu.x()) + c.z() * (p.y() - mu.y()); }
  };
  std::vector<Eigen::Vector3d> sth(pts.size());  // (s, t, height along the normal)
  std::vector<double> sigma(pts.size());
  FlatIndex idx(pts.size() / 16 + 16);
  std::vector<std::uint32_t> cell_of(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d p = pts[i].cast<double>();
    const Eigen::Vector2d st = basis.coords(p);
    sth[i] = {st.x(), st.y(), (p - basis.origin).dot(basis.normal)};
    const double z = p.norm();
    sigma[i] = noise_coeff * z * z;
    cell_of[i] = idx.insert(CellKey::pack(static_cast<std::int64_t>(std::floor(st.x() / cell)),
                                          static_cast<std::int64_t>(std::floor(st.y() / cell))));
  }
  std::vector<Fit> fit(idx.size());
  // Two passes: a plain fit, then a refit without the points more than 3 sigma off it, so that the side
  // walls of a pocket do not tilt the fit of its floor next to them.
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Moments> m(idx.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Fit& f = fit[cell_of[i]];
      if (pass == 0 || !f.ok || std::abs(sth[i].z() - f.at(sth[i])) <= 3.0 * sigma[i]) m[cell_of[i]].add(sth[i]);
    }
    std::vector<Fit> next(idx.size());
    for (std::uint32_t c = 0; c < idx.size(); ++c) {
      std::int64_t ci, cj;
      CellKey::unpack(idx.key(c), ci, cj);
      Moments w;
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj) {
          const std::uint32_t n = idx.find(CellKey::pack(ci + di, cj + dj));
          if (n != FlatIndex::kNone) w.add(m[n]);
        }
      if (w.n < 12) continue;  // too few pixels to beat the raw noise
      const Eigen::Vector2d mu(w.s / w.n, w.t / w.n);
      const double hm = w.h / w.n;
      Eigen::Matrix2d C;
      C << w.ss / w.n - mu.x() * mu.x(), w.st / w.n - mu.x() * mu.y(), w.st / w.n - mu.x() * mu.y(),
          w.tt / w.n - mu.y() * mu.y();
      if (C.determinant() <= 1e-6 * cell * cell * cell * cell) continue;  // points on a line: no plane
      const Eigen::Vector2d g = C.ldlt().solve(Eigen::Vector2d(w.sh / w.n - mu.x() * hm, w.th / w.n - mu.y() * hm));
      next[c] = {true, mu, {hm, g.x(), g.y()}};
    }
    fit.swap(next);
  }
  std::vector<Eigen::Vector3d> out(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Fit& f = fit[cell_of[i]];
    double h = sth[i].z();
    if (f.ok && std::abs(h - f.at(sth[i])) < std::max(5.0 * sigma[i], 0.5 * cell)) h = f.at(sth[i]);
    out[i] = basis.point(sth[i].x(), sth[i].y()) + h * basis.normal;
  }
  return out;
}

const std::array<std::array<int, 3>, 26>& neighbours26() {
  static const auto offsets = [] {
    std::array<std::array<int, 3>, 26> o{};
    int n = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
          if (dx || dy || dz) o[n++] = {dx, dy, dz};
    return o;
  }();
  return offsets;
}

std::uint64_t offsetKey(std::uint64_t key, const std::array<int, 3>& d) {
  std::int64_t i, j, k;
  VoxelKey::unpack(key, i, j, k);
  return VoxelKey::pack(i + d[0], j + d[1], k + d[2]);
}

}  // namespace

DiffResult ChangeDetector::run(const Scan& before, const Scan& after, const Plane& plane,
                               const std::optional<Courses>& courses) const {
  const auto t_start = Clock::now();
  const DiffParams& P = params_;
  DiffResult R;
  // The courses' up direction in the plane (a wall leaning by a degree still has horizontal courses).
  Eigen::Vector3d course_up = Eigen::Vector3d::Zero();
  if (courses) {
    const Eigen::Vector3d n = Plane(plane.coeffs).normal();
    course_up = courses->up - courses->up.dot(n) * n;
    if (!course_up.allFinite() || !(course_up.norm() > 0.5 * courses->up.norm()) || !(courses->up.norm() > 0))
      throw ParameterError("diff: the courses' up direction must be finite and lie along the wall plane, not across it");
    if (!(std::isfinite(courses->height_m) && courses->height_m > 0))
      throw ParameterError("diff: the course height must be > 0 m");
    if (!std::isfinite(courses->foot)) throw ParameterError("diff: the courses' foot must be finite");
    course_up.normalize();
  }
  R.before_points = countFinite(before);
  R.after_points = countFinite(after);
  if (R.before_points == 0) throw DataError("diff: the before cloud is empty (no finite point)");
  if (R.after_points == 0) throw DataError("diff: the after cloud is empty (no finite point)");
  const Plane wall(plane.coeffs);  // re-normalizes and rejects a zero normal

  auto t = Clock::now();
  // The before frame usually is the common frame: its points are then used in place.
  std::vector<Eigen::Vector3f> B_moved, A_moved;
  auto inCommon = [](const Scan& scan, std::vector<Eigen::Vector3f>& store) -> const std::vector<Eigen::Vector3f>& {
    if (scan.T_common_sensor.matrix() == Eigen::Matrix4d::Identity()) return scan.points;
    store = toCommon(scan);
    return store;
  };
  const std::vector<Eigen::Vector3f>& B = inCommon(before, B_moved);
  const std::vector<Eigen::Vector3f>& A = inCommon(after, A_moved);
  const detail::DepthBuffer bufB(before), bufA(after);
  const Rigid Tb_inv(before.T_common_sensor.inverse().cast<float>());
  const Rigid Ta_inv(after.T_common_sensor.inverse().cast<float>());
  R.stages_ms["buffers"] = msSince(t);

  // Depth change along a ray that counts as a moved surface: the larger of half a leaf (registration error
  // and the leaf's own extent) and noise_sigmas of the difference of two noisy readings.
  const float half_voxel = static_cast<float>(0.5 * P.voxel_m);
  const float sigma_k = static_cast<float>(P.noise_sigmas * std::sqrt(2.0) * P.noise_coeff_per_m);
  auto tolerance = [&](float z) { return std::max(half_voxel, sigma_k * z * z); };
  auto classify = [&](const Eigen::Vector3f& q, const detail::DepthBuffer& buf, int& px) {
    px = buf.pixelOf(q);
    if (px < 0) return Visibility::Unobserved;
    const float d = buf.depth(px);
    if (d == 0.0f) return Visibility::Unobserved;
    const float tol = tolerance(q.z());
    if (d > q.z() + tol) return Visibility::SeenThrough;
    if (d < q.z() - tol) return Visibility::Hidden;
    return Visibility::Kept;
  };

  // 1. Every before point against the after frame's depth image. After pixels are tagged with what the
  // before points projecting there found (bit 1 kept, bit 2 seen through) for the shadow inference below.
  t = Clock::now();
  constexpr std::uint8_t kTagKept = 1, kTagSeen = 2;
  const int wA = bufA.width(), hA = bufA.height();
  std::vector<Visibility> status(B.size(), Visibility::Unobserved);
  std::vector<std::uint8_t> tagA(static_cast<std::size_t>(wA) * hA, 0);
  std::vector<std::pair<std::uint32_t, int>> no_reading;  // before point, after pixel without a reading
  for (std::size_t i = 0; i < B.size(); ++i) {
    if (!finite(B[i])) continue;
    int px;
    status[i] = classify(Ta_inv * B[i], bufA, px);
    R.seen_through += status[i] == Visibility::SeenThrough;
    R.unobserved += status[i] == Visibility::Unobserved || status[i] == Visibility::Hidden;
    if (status[i] == Visibility::Kept) tagA[static_cast<std::size_t>(px)] |= kTagKept;
    else if (status[i] == Visibility::SeenThrough) tagA[static_cast<std::size_t>(px)] |= kTagSeen;
    else if (status[i] == Visibility::Unobserved && px >= 0) no_reading.emplace_back(static_cast<std::uint32_t>(i), px);
  }
  R.stages_ms["classify"] = msSince(t);

  // 1b. Removal evidence per before point: 1 seen through, 0 kept. A point whose after pixel has no reading
  // although the projector ray from the point (had it stayed) is clear in the after frame would have been
  // lit and read with probability 0.99 (random dropouts): its surface is gone, and the background behind it
  // is in the hole rim's projector shadow. The projector sits on the camera's x axis, so that ray stays on
  // the point's image row, crossing column u at disparity d(q) + |u - u_q| (px); it is blocked where an
  // after reading lies in front of it. Rim pixels: an intact pixel next to a hole loses its reading to the
  // depth edge with probability p = edge_dropout, as the hole's first pixel does. Between an intact and a
  // seen-through reading the lone unread pixel is either side's edge pixel, equally likely: 0.5. Next to
  // an intact reading only (the hole side is a projector shadow, or a receding face lost at grazing
  // incidence), it is the intact edge pixel only if that one dropped (p) while its intact neighbour was
  // read, and the hole's if the intact edge pixel was read (1 - p): it counts 1 - p. (Counting it 0 lost
  // a pixel row along every shadowed rim: mockup30 steps at -5 to -6 %.)
  t = Clock::now();
  std::vector<float> weight(B.size(), 0.0f);
  std::vector<char> judged(B.size(), 0);
  // Background seen beside or through the wall (more than max_depth_m behind its plane) is not the wall and
  // cannot be demolished: its far, noisy readings (sigma 8 mm at 2.4 m) otherwise make 1 cm^2 regions.
  std::vector<char> background(B.size(), 0);
  for (std::size_t i = 0; i < B.size(); ++i) {
    if (!finite(B[i])) continue;
    background[i] = wall.signedDistance(B[i].cast<double>()) < -P.max_depth_m;
    if (background[i]) continue;
    judged[i] = status[i] == Visibility::Kept || status[i] == Visibility::SeenThrough;
    if (status[i] == Visibility::SeenThrough) weight[i] = 1.0f;
  }
  if (P.projector_baseline_m != 0.0 && R.seen_through > 0 && bufA.minDepth() > 0.0f) {
    const float fb = bufA.fx() * static_cast<float>(std::abs(P.projector_baseline_m));
    const int dir = P.projector_baseline_m > 0 ? 1 : -1;
    const float d_max = fb / bufA.minDepth();
    auto projectorClear = [&](const Eigen::Vector3f& q, int px) {
      const float uq = bufA.column(q), dq = fb / q.z();
      const int row = (px / wA) * wA;
      for (int u = px % wA + dir; u >= 0 && u < wA; u += dir) {
        const float d_ray = dq + static_cast<float>(dir) * (static_cast<float>(u) - uq);
        if (d_ray > d_max) break;  // nearer than any reading: nothing can block it any more
        if (d_ray <= 0.0f) continue;
        const float z = bufA.depth(row + u), z_ray = fb / d_ray;
        if (z > 0.0f && z < z_ray - tolerance(z_ray)) return false;
      }
      return true;
    };
    const float keep_side = static_cast<float>(1.0 - P.edge_dropout);
    for (const auto& [i, px] : no_reading) {
      if (background[i] || !projectorClear(Ta_inv * B[i], px)) continue;
      const int u = px % wA, v = px / wA;
      std::uint8_t nbr = 0;
      if (u > 0) nbr |= tagA[static_cast<std::size_t>(px - 1)];
      if (u + 1 < wA) nbr |= tagA[static_cast<std::size_t>(px + 1)];
      if (v > 0) nbr |= tagA[static_cast<std::size_t>(px - wA)];
      if (v + 1 < hA) nbr |= tagA[static_cast<std::size_t>(px + wA)];
      judged[i] = 1;
      weight[i] = !(nbr & kTagKept) ? 1.0f : (nbr & kTagSeen) ? 0.5f : keep_side;
      R.shadow_inferred += weight[i];
    }
  }
  R.stages_ms["shadow"] = msSince(t);

  // 2. Candidate leaves (holding removal evidence), their vote and the octree comparison with after.
  t = Clock::now();
  const Grid grid(P.voxel_m);
  FlatIndex vox(std::max<std::size_t>(1024, R.seen_through / 8));
  std::vector<VoxelStat> vs;
  std::vector<std::uint32_t> voxel_of(B.size(), FlatIndex::kNone);
  for (std::size_t i = 0; i < B.size(); ++i) {
    if (weight[i] <= 0.0f) continue;
    const std::uint32_t v = vox.insert(grid.key(B[i]));
    if (v == vs.size()) vs.emplace_back();
    vs[v].removed += status[i] == Visibility::SeenThrough;
    vs[v].evidence += weight[i];
    ++vs[v].judged;
    voxel_of[i] = v;
  }
  // Only points near a candidate can share its leaf: coarse tile masks of both images (organized scans)
  // spare the other ~300k points of each frame their hash lookups.
  // A lone evidence pixel (no evidence among its 8 image neighbours) is the 0.13 % of false see-through
  // readings at 3 sigma scattered over the whole image: it marks no tile, and a leaf holding only such
  // pixels can neither start nor extend a region (it may still be a rim leaf: a pixel's worth of area).
  std::vector<char> supported(B.size(), 1);
  if (bufB.organized()) {
    const int w = bufB.width(), h = bufB.height();
    for (std::size_t i = 0; i < B.size(); ++i) {
      if (voxel_of[i] == FlatIndex::kNone) continue;
      const int u = static_cast<int>(i) % w, v = static_cast<int>(i) / w;
      int n = 0;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int uu = u + du, vv = v + dv;
          if ((du || dv) && uu >= 0 && vv >= 0 && uu < w && vv < h) n += weight[static_cast<std::size_t>(vv * w + uu)] > 0.0f;
        }
      supported[i] = n > 0;
      if (supported[i]) vs[voxel_of[i]].supported = true;
    }
  } else {
    for (auto& v : vs) v.supported = true;
  }
  const TileMask near_b = bufB.organized() ? TileMask(bufB.width(), bufB.height(), [&](auto&& mark) {
    for (std::size_t i = 0; i < B.size(); ++i)
      if (voxel_of[i] != FlatIndex::kNone && supported[i]) mark(static_cast<int>(i));
  }) : TileMask();
  const TileMask near_a = bufA.organized() ? TileMask(bufA.width(), bufA.height(), [&](auto&& mark) {
    for (std::size_t i = 0; i < B.size(); ++i)
      if (voxel_of[i] != FlatIndex::kNone && supported[i]) {
        const int px = bufA.pixelOf(Ta_inv * B[i]);
        if (px >= 0) mark(px);
      }
  }) : TileMask();
  if (!vs.empty()) {
    near_b.forEachNear(B.size(), [&](std::size_t i) {
      if (!judged[i] || weight[i] > 0.0f) return;
      const std::uint32_t v = vox.find(grid.key(B[i]));
      if (v == FlatIndex::kNone) return;
      vs[v].kept += status[i] == Visibility::Kept;
      ++vs[v].judged;
    });
    near_a.forEachNear(A.size(), [&](std::size_t j) {
      if (!finite(A[j])) return;
      const std::uint32_t v = vox.find(grid.key(A[j]));
      if (v != FlatIndex::kNone) vs[v].after_occupied = true;
    });
  }
  // A leaf is demolished when most of its observed before surface is seen through and no after point
  // occupies it: occupied before, not after (Sect. 4.6), confirmed as free space rather than unobserved.
  // Leaves whose evidence is mostly the shadow inference may only extend such a region.
  for (auto& s : vs) {
    s.core = s.supported && s.removed > 0 && s.removed >= s.kept && !s.after_occupied;
    s.grow = s.supported && !s.after_occupied && 2.0f * s.evidence >= static_cast<float>(s.judged);
  }
  R.stages_ms["voxels"] = msSince(t);

  // 3. Regions: 26-connected clusters of demolished leaves, small ones dropped as noise; they then grow
  // through leaves of inferred removal (the shadow band of a hole), and finally the rim leaves (partly
  // removed, so still occupied after) join the region they touch, so that the area reaches the rim.
  t = Clock::now();
  const auto& nb = neighbours26();
  std::vector<std::vector<std::uint32_t>> region_core;
  {
    std::vector<char> visited(vs.size(), 0);
    std::vector<std::uint32_t> stack, members;
    for (std::uint32_t s = 0; s < vs.size(); ++s) {
      if (!vs[s].core || visited[s]) continue;
      members.clear();
      stack.assign(1, s);
      visited[s] = 1;
      while (!stack.empty()) {
        const std::uint32_t c = stack.back();
        stack.pop_back();
        members.push_back(c);
        for (const auto& d : nb) {
          const std::uint32_t n = vox.find(offsetKey(vox.key(c), d));
          if (n != FlatIndex::kNone && vs[n].core && !visited[n]) {
            visited[n] = 1;
            stack.push_back(n);
          }
        }
      }
      if (members.size() < static_cast<std::size_t>(P.min_region_voxels)) continue;
      const int id = static_cast<int>(region_core.size());
      for (auto m : members) vs[m].region = id;
      region_core.push_back(members);
    }
    // Growth, breadth-first from every region at once in region order (deterministic).
    std::vector<std::uint32_t> frontier;
    for (const auto& rc : region_core) frontier.insert(frontier.end(), rc.begin(), rc.end());
    for (std::size_t f = 0; f < frontier.size(); ++f) {
      const std::uint32_t c = frontier[f];
      for (const auto& d : nb) {
        const std::uint32_t n = vox.find(offsetKey(vox.key(c), d));
        if (n == FlatIndex::kNone || vs[n].region >= 0 || !vs[n].grow) continue;
        vs[n].region = vs[c].region;
        frontier.push_back(n);
      }
    }
  }
  R.regions.resize(region_core.size());
  std::vector<int> rim_region(vs.size(), -1);
  for (std::uint32_t s = 0; s < vs.size(); ++s) {
    if (vs[s].region >= 0) {
      ++R.regions[static_cast<std::size_t>(vs[s].region)].removed_voxels;
      continue;
    }
    for (const auto& d : nb) {
      const std::uint32_t n = vox.find(offsetKey(vox.key(s), d));
      if (n != FlatIndex::kNone && vs[n].region >= 0 && (rim_region[s] < 0 || vs[n].region < rim_region[s]))
        rim_region[s] = vs[n].region;
    }
    if (rim_region[s] >= 0) ++R.regions[static_cast<std::size_t>(rim_region[s])].removed_voxels;
  }
  auto regionOfVoxel = [&](std::uint32_t v) { return vs[v].region >= 0 ? vs[v].region : rim_region[v]; };
  std::vector<int> point_region(B.size(), -1);
  for (std::size_t i = 0; i < B.size(); ++i)
    if (voxel_of[i] != FlatIndex::kNone) point_region[i] = regionOfVoxel(voxel_of[i]);
  R.stages_ms["regions"] = msSince(t);

  // 4. Area on the wall plane: per leaf-sized plane cell, the fraction of its judged before surface that is
  // demolished (evidence-weighted counts of pixels, which sample the surface uniformly at this scale).
  // Fractions make the rim cells count for what they are, where a whole-leaf count would lose about half a
  // leaf along every edge.
  t = Clock::now();
  const PlaneGrid pgrid(wall, P.voxel_m);
  FlatIndex cells(1024);
  std::vector<CellStat> cs;
  // Each before point is placed on the plane along its own before ray (a central projection), for an
  // organized scan: then a cell's points and its count of rays (below) agree pixel for pixel, where an
  // orthogonal projection of noisy points moves pixels across cell borders (-5 % at a 9 degree view) and
  // sends the floor in front of the wall into the wall's bottom cells.
  const Eigen::Isometry3d T_b = before.T_common_sensor;
  const Eigen::Vector4d plane_s = wall.transformed(T_b.inverse()).coeffs;  // in before's sensor frame
  auto rayPoint = [&](int u, int v, Eigen::Vector3f& p) {
    const Eigen::Vector3d d((u - bufB.cx()) / bufB.fx(), (v - bufB.cy()) / bufB.fy(), 1.0);
    const double den = plane_s.head<3>().dot(d);
    if (std::abs(den) < 1e-9) return false;
    const double z = -plane_s[3] / den;
    if (!(z > 0)) return false;
    p = (T_b * (z * d)).cast<float>();
    return true;
  };
  const bool by_ray = bufB.organized();
  const int wB = bufB.width(), hB = bufB.height();
  // Only points on the plane to within the noise tolerance go along their ray: a surface behind it (a
  // neighbour's side face seen through an older hole, a crater's floor) is projected orthogonally, which
  // gives a side face no area instead of the older hole's.
  auto on_plane = [&](std::size_t i) {
    return std::abs(wall.signedDistance(B[i].cast<double>())) <= tolerance((Tb_inv * B[i]).z());
  };
  auto areaKey = [&](std::size_t i) {
    Eigen::Vector3f p;
    if (by_ray && on_plane(i) && rayPoint(static_cast<int>(i) % wB, static_cast<int>(i) / wB, p)) return pgrid.key(p);
    return pgrid.key(B[i]);
  };
  // Area of the wall plane that before pixel (u, v) covers: z^2 / (fx fy |n.d|), d = (x/z, y/z, 1) its
  // ray and z the depth where that ray meets the plane. Summing footprints integrates the area without the
  // aliasing between the pixel lattice and the cell lattice (a cell holds 5 or 6 columns of pixels).
  auto footprint = [&](int u, int v) {
    const Eigen::Vector3d d((u - bufB.cx()) / bufB.fx(), (v - bufB.cy()) / bufB.fy(), 1.0);
    const double den = plane_s.head<3>().dot(d);
    if (std::abs(den) < 1e-9) return 0.0;
    const double z = -plane_s[3] / den;
    return z > 0 ? z * z / (static_cast<double>(bufB.fx()) * bufB.fy() * std::abs(den)) : 0.0;
  };
  // Orthogonal projection onto the plane of the surface patch a pixel off the plane sees: the patch is
  // z^2 / (fx fy |m.d|) on a surface of normal m, and projects to |m.n| of that. m comes from the
  // neighbours 2 px away (a brick's top face seen through an older hole above it has m.n ~ 0 and must not
  // count, where its pixels' footprints on the plane would fill the rim cells: +8 % on such a brick). No
  // neighbours, no area.
  const Eigen::Vector3f n_f = wall.normal().cast<float>();
  auto projectedFootprint = [&](int u, int v) {
    if (u < 2 || v < 2 || u + 2 >= wB || v + 2 >= hB) return 0.0;
    const auto at = [&](int uu, int vv) -> const Eigen::Vector3f& { return B[static_cast<std::size_t>(vv * wB + uu)]; };
    const Eigen::Vector3f &l = at(u - 2, v), &r = at(u + 2, v), &t = at(u, v - 2), &b = at(u, v + 2);
    if (!finite(l) || !finite(r) || !finite(t) || !finite(b)) return 0.0;
    const Eigen::Vector3f m = (r - l).cross(b - t);
    if (!(m.norm() > 0.0f)) return 0.0;
    const Eigen::Vector3f mu = m.normalized();
    const Eigen::Vector3f q = Tb_inv * at(u, v);
    const Eigen::Vector3f mu_s = Tb_inv.linear() * mu;
    const double cos_md = std::max(0.1, static_cast<double>(std::abs(mu_s.dot(q / q.z()))));
    return static_cast<double>(q.z()) * q.z() / (static_cast<double>(bufB.fx()) * bufB.fy() * cos_md) * std::abs(mu.dot(n_f));
  };
  // The plane cell where the ray of before pixel (u, v) meets the wall plane (kNone if none).
  auto rayCell = [&](int u, int v, Eigen::Vector3f& p) {
    return rayPoint(u, v, p) ? cells.find(pgrid.key(p)) : FlatIndex::kNone;
  };
  std::vector<std::uint64_t> area_key(B.size(), 0);
  for (std::size_t i = 0; i < B.size(); ++i) {
    if (point_region[i] < 0) continue;
    area_key[i] = areaKey(i);
    const std::uint32_t c = cells.insert(area_key[i]);
    if (c == cs.size()) cs.emplace_back();
    ++cs[c].removed;
    cs[c].removed_w += weight[i];
    if (by_ray) {
      const int u = static_cast<int>(i) % wB, v = static_cast<int>(i) / wB;
      if (on_plane(i)) cs[c].removed_a += weight[i] * footprint(u, v);
      else cs[c].removed_a_off += weight[i] * projectedFootprint(u, v);
    }
    cs[c].removed_sum += static_cast<double>(weight[i]) * B[i].cast<double>();
    if (cs[c].region < 0) cs[c].region = point_region[i];
  }
  // Points far in front of the plane (the floor before the wall projects onto its bottom cells, tubes) are
  // not wall surface and must not dilute a cell's fraction.
  const double front_band_m = 2.0 * P.voxel_m;
  if (!cs.empty() && !by_ray)  // organized scans measure footprints and need no count
    for (std::size_t i = 0; i < B.size(); ++i)
      if (judged[i] && wall.signedDistance(B[i].cast<double>()) <= front_band_m) {
        const std::uint32_t c = cells.find(areaKey(i));
        if (c != FlatIndex::kNone) ++cs[c].observed;
      }
  // Before pixels without a reading next to demolished ones: the before frame's own depth edges (the rim
  // of an older hole, the wall's end) drop a fraction p = edge_dropout of the pixels on both sides. The same
  // reasoning as for the after frame's rim, with every read 4-neighbour counted (the background seen through
  // an older hole too: it says the pixel may be that hole's): 1 between demolished readings, 0.5 between a
  // demolished and any other reading, p next to a single demolished reading with the others unread (the
  // surface's edge pixel dropped, or the older hole's shadow), at the cell where its ray meets the wall
  // plane. (Leaving the background out counted such pixels whole: +1 % of all area, above older holes.)
  // Organized scans only (image adjacency).
  if (by_ray && !cs.empty()) {
    auto removedAt = [&](int px) {
      const auto j = static_cast<std::size_t>(px);
      return point_region[j] >= 0 && weight[j] >= 0.5f;
    };
    std::vector<char> seen(static_cast<std::size_t>(wB) * hB, 0);
    const int du[4] = {-1, 1, 0, 0}, dv[4] = {0, 0, -1, 1};
    for (std::size_t i = 0; i < B.size(); ++i) {
      if (!removedAt(static_cast<int>(i))) continue;
      const int u0 = static_cast<int>(i) % wB, v0 = static_cast<int>(i) / wB;
      for (int k = 0; k < 4; ++k) {
        const int u = u0 + du[k], v = v0 + dv[k];
        if (u < 0 || v < 0 || u >= wB || v >= hB) continue;
        const int px = v * wB + u;
        if (seen[static_cast<std::size_t>(px)] || finite(B[static_cast<std::size_t>(px)])) continue;
        seen[static_cast<std::size_t>(px)] = 1;
        int read = 0, removed = 0;
        for (int m = 0; m < 4; ++m) {
          const int uu = u + du[m], vv = v + dv[m];
          if (uu < 0 || vv < 0 || uu >= wB || vv >= hB) continue;
          const auto j = static_cast<std::size_t>(vv * wB + uu);
          if (!finite(B[j])) continue;
          ++read;
          removed += removedAt(static_cast<int>(j));
        }
        const float w = removed < read ? 0.5f : read >= 2 ? 1.0f : static_cast<float>(P.edge_dropout);
        Eigen::Vector3f p;
        const std::uint32_t c = rayCell(u, v, p);
        if (c == FlatIndex::kNone) continue;
        cs[c].removed_w += w;
        cs[c].removed_a += w * footprint(u, v);
        cs[c].removed_sum += static_cast<double>(w) * p.cast<double>();
        ++cs[c].observed;
      }
    }
  }
  const double cell_area = P.voxel_m * P.voxel_m;
  // Organized scans: the cell's demolished footprints, so that a cell on the rim of an older hole (or of
  // the wall), which holds wall pixels only on its intact part, counts partly. Unorganized scans have no
  // footprints: the fraction of the cell's judged points near the plane.
  std::vector<Eigen::Vector3d> centroid_sum(R.regions.size(), Eigen::Vector3d::Zero());
  for (std::uint32_t c = 0; c < cs.size(); ++c) {
    // On-plane footprints are summed as they are: a cell's pixel count aliases between 5 and 6 columns and
    // rows, so only the sum over cells is exact. Off-plane footprints (orthogonally projected, they can
    // pile up) only fill what the cell has left.
    const double a = by_ray ? cs[c].removed_a + std::min(cs[c].removed_a_off, std::max(0.0, cell_area - cs[c].removed_a))
                            : cell_area * std::min(1.0, cs[c].removed_w / std::max(1u, cs[c].observed));
    const double f = std::min(1.0, a / cell_area);
    auto& reg = R.regions[static_cast<std::size_t>(cs[c].region)];
    reg.area_m2 += a;
    centroid_sum[static_cast<std::size_t>(cs[c].region)] += a * cs[c].removed_sum / cs[c].removed_w;
    R.cells.push_back({pgrid.center(cells.key(c)), f, cs[c].region});
  }
  for (std::size_t r = 0; r < R.regions.size(); ++r) {
    if (R.regions[r].area_m2 > 0) R.regions[r].centroid = centroid_sum[r] / R.regions[r].area_m2;
    R.area_m2 += R.regions[r].area_m2;
  }
  if (by_ray) {
    R.face_area_m2 = 0.0;
    for (const CellStat& c : cs) R.face_area_m2 += c.removed_a;
  }
  // 4b. Occlusion completion (docs/change.md): a foreground obstacle (a tube) hides part of a brick from the
  // before view and the after view alike, and no pose at the camera's height sees behind it (a conduit over
  // a course from above). A unit spans its course's height, so within one course a vertical strip of wall is
  // one unit (or straddles a joint): the demolished fraction of what the before view sees of the strip is
  // taken for the part an obstacle hides. Hidden: a before reading in front of the plane that the after
  // view does not see through (an obstacle still there), whose ray meets the plane in a course.
  if (courses && by_ray && !cs.empty()) {
    const auto t_completion = Clock::now();
    const Eigen::Vector3d across = course_up.cross(wall.normal());
    const double H = courses->height_m, strip = P.completion_strip_m;
    // The rows and columns that can share a strip and a course with a region pixel: its box, widened by a
    // course height at the nearest region pixel's depth.
    int u0 = wB, u1 = -1, v0 = hB, v1 = -1;
    float z_min = std::numeric_limits<float>::infinity();
    for (std::size_t i = 0; i < B.size(); ++i) {
      if (point_region[i] < 0) continue;
      const int u = static_cast<int>(i) % wB, v = static_cast<int>(i) / wB;
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
      z_min = std::min(z_min, (Tb_inv * B[i]).z());
    }
    const int pad = static_cast<int>(std::ceil(H * std::max(bufB.fx(), bufB.fy()) / std::max(0.05f, z_min))) + 2;
    u0 = std::max(0, u0 - pad), u1 = std::min(wB - 1, u1 + pad), v0 = std::max(0, v0 - pad), v1 = std::min(hB - 1, v1 + pad);
    // Each pixel of the box: what it shows of the wall, and the height and strip where its ray meets it.
    enum Shows : std::uint8_t { kNothing, kIntact, kDemolished, kHidden };
    const int bw = u1 - u0 + 1, bh = v1 - v0 + 1;
    std::vector<Shows> shows(static_cast<std::size_t>(std::max(0, bw * bh)), kNothing);
    std::vector<double> height(shows.size(), 0.0), along(shows.size(), 0.0);
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        const auto i = static_cast<std::size_t>(v * wB + u);
        const auto k = static_cast<std::size_t>((v - v0) * bw + (u - u0));
        Eigen::Vector3f p;
        if (!finite(B[i]) || !rayPoint(u, v, p)) continue;
        height[k] = course_up.dot(p.cast<double>()) - courses->foot;
        along[k] = across.dot(p.cast<double>());
        if (on_plane(i)) {
          if (judged[i]) shows[k] = point_region[i] >= 0 && weight[i] > 0.0f ? kDemolished : kIntact;
        } else if (wall.signedDistance(B[i].cast<double>()) > 0 && status[i] != Visibility::SeenThrough &&
                   // a reading in front within a leaf of the foot is the floor before the wall
                   course_up.dot(B[i].cast<double>()) - courses->foot > P.voxel_m) {
          shows[k] = kHidden;
        }
      }
    // The courses' phase, measured: the caller's foot may be off by a centimetre (a floor line seen from
    // 1.5 m under a tilt read to half a degree), and a fill against the wrong line takes the next course's
    // strip. The region's visible horizontal edges (a demolished reading, then within 3 px up or down the
    // column an intact one, nothing but unjudged pixels between) lie on joints; each gives its offset from
    // the nearest line. Rim effects pull top and bottom edges inward alike, so their median cancels them
    // where both are seen; too few edges, or edges that disagree, and nothing is completed.
    std::vector<double> offsets;
    for (int u = 0; u < bw; ++u)
      for (int v = 0; v < bh; ++v) {
        const auto k = static_cast<std::size_t>(v * bw + u);
        if (shows[k] != kDemolished) continue;
        for (const int dir : {-1, 1}) {
          for (int step = 1; step <= 4; ++step) {
            const int vv = v + dir * step;
            if (vv < 0 || vv >= bh) break;
            const Shows o = shows[static_cast<std::size_t>(vv * bw + u)];
            if (o == kNothing) continue;
            if (o == kIntact) {
              const double e = 0.5 * (height[k] + height[static_cast<std::size_t>(vv * bw + u)]);
              offsets.push_back(e - H * std::round(e / H));
            }
            break;
          }
        }
      }
    double phase = 0;
    bool phased = offsets.size() >= 10;
    if (phased) {
      std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
      phase = offsets[offsets.size() / 2];
      std::vector<double> dev;
      for (double o : offsets) dev.push_back(std::abs(o - phase));
      std::nth_element(dev.begin(), dev.begin() + dev.size() / 2, dev.end());
      phased = dev[dev.size() / 2] <= 0.1 * H;  // half the edges within a tenth of a course of the median
    }
    if (phased) R.course_phase_m = phase;
    struct Strip {
      double visible = 0, demolished = 0, hidden = 0;
      std::vector<std::pair<int, double>> by_region;
    };
    std::unordered_map<std::uint64_t, Strip> strips;
    for (int v = v0; phased && v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        const auto k = static_cast<std::size_t>((v - v0) * bw + (u - u0));
        const double h = height[k] - phase;
        if (shows[k] == kNothing || h < 0) continue;
        const auto i = static_cast<std::size_t>(v * wB + u);
        Strip& st = strips[CellKey::pack(static_cast<std::int64_t>(std::floor(along[k] / strip)),
                                         static_cast<std::int64_t>(std::floor(h / H)))];
        const double a = footprint(u, v);
        if (shows[k] == kHidden) {
          st.hidden += a;
          continue;
        }
        st.visible += a;
        if (shows[k] != kDemolished) continue;
        st.demolished += weight[i] * a;
        auto it = std::find_if(st.by_region.begin(), st.by_region.end(), [&](const auto& e) { return e.first == point_region[i]; });
        if (it == st.by_region.end()) st.by_region.emplace_back(point_region[i], weight[i] * a);
        else it->second += weight[i] * a;
      }
    // A strip lends its fraction when it is seen over a quarter of its course and mostly went: a sliver of
    // a region across a course line is no unit of that course.
    const double min_visible = P.completion_min_visible * strip * H;
    for (const auto& [key, st] : strips) {
      if (st.hidden <= 0 || st.visible < min_visible || 2 * st.demolished < st.visible) continue;
      const auto best = std::max_element(st.by_region.begin(), st.by_region.end(),
                                         [](const auto& a, const auto& b) { return a.second < b.second || (a.second == b.second && a.first > b.first); });
      R.regions[static_cast<std::size_t>(best->first)].occlusion_fill_m2 += std::min(1.0, st.demolished / st.visible) * st.hidden;
    }
    for (Region& reg : R.regions) {
      reg.area_m2 += reg.occlusion_fill_m2;
      R.area_m2 += reg.occlusion_fill_m2;
      R.face_area_m2 += reg.occlusion_fill_m2;
      R.occlusion_fill_m2 += reg.occlusion_fill_m2;
    }
    R.stages_ms["completion"] = msSince(t_completion);
  }
  R.stages_ms["area"] = msSince(t);

  // 5. The XOR's other half: after points that lie behind a demolished before point along the before ray
  // (newly exposed surface), in leaves the before frame did not occupy, and not so deep that they are
  // background seen through a hole.
  t = Clock::now();
  std::vector<std::uint32_t> new_idx;
  std::vector<int> new_region;
  if (!R.regions.empty()) {
    // Only after pixels near a region's own after pixels can see its new surface: a surface up to
    // max_depth_m behind a region point appears displaced by the parallax of the cameras' baseline t,
    // at most fx |t| (1/z - 1/(z + max_depth)) px, which the mask's dilation covers.
    float z_min = std::numeric_limits<float>::max();
    for (std::size_t i = 0; i < B.size(); ++i)
      if (point_region[i] >= 0) z_min = std::min(z_min, (Ta_inv * B[i]).z());
    const double baseline_m = (after.T_common_sensor.translation() - before.T_common_sensor.translation()).norm();
    const double parallax_px =
        z_min > 0 ? bufA.fx() * baseline_m * (1.0 / z_min - 1.0 / (z_min + P.max_depth_m)) : 1e9;
    const int dilate = 1 + static_cast<int>(std::ceil(parallax_px / TileMask::kTile));
    const TileMask near_region = bufA.organized() && parallax_px < 4.0 * bufA.width()
                                     ? TileMask(bufA.width(), bufA.height(), [&](auto&& mark) {
                                         for (std::size_t i = 0; i < B.size(); ++i)
                                           if (point_region[i] >= 0) {
                                             const int px = bufA.pixelOf(Ta_inv * B[i]);
                                             if (px >= 0) mark(px);
                                           }
                                       }, dilate)
                                     : TileMask();
    near_region.forEachNear(A.size(), [&](std::size_t j) {
      if (!finite(A[j])) return;
      int px;
      if (classify(Tb_inv * A[j], bufB, px) != Visibility::Hidden) return;
      const std::int32_t ib = bufB.pointAt(px);
      if (ib < 0 || point_region[static_cast<std::size_t>(ib)] < 0) return;
      if (wall.signedDistance(A[j].cast<double>()) < -P.max_depth_m) return;
      new_idx.push_back(static_cast<std::uint32_t>(j));
      new_region.push_back(point_region[static_cast<std::size_t>(ib)]);
    });
  }
  FlatIndex new_vox(std::max<std::size_t>(64, new_idx.size() / 4));
  std::vector<std::uint32_t> new_vox_of(new_idx.size());
  for (std::size_t n = 0; n < new_idx.size(); ++n) new_vox_of[n] = new_vox.insert(grid.key(A[new_idx[n]]));
  std::vector<char> in_before(new_vox.size(), 0);
  const TileMask near_new = bufB.organized() ? TileMask(bufB.width(), bufB.height(), [&](auto&& mark) {
    for (const auto j : new_idx) {
      const int px = bufB.pixelOf(Tb_inv * A[j]);
      if (px >= 0) mark(px);
    }
  }) : TileMask();
  if (new_vox.size())
    near_new.forEachNear(B.size(), [&](std::size_t i) {
      if (!finite(B[i])) return;
      const std::uint32_t v = new_vox.find(grid.key(B[i]));
      if (v != FlatIndex::kNone) in_before[v] = 1;
    });
  // Per region: the removed (front) sheet and the new (back) sheet.
  std::vector<std::vector<Eigen::Vector3f>> front_pts(R.regions.size()), back_pts(R.regions.size());
  // A front point must share its area cell with two other demolished points: a lone false see-through
  // point (0.13 % of pixels at 3 sigma) beside a region counts for its 1/34 of a cell in the area, but as a
  // noise extreme it would stretch the hull.
  constexpr std::uint32_t kMinHullCellPoints = 3;
  for (std::size_t i = 0; i < B.size(); ++i)
    if (point_region[i] >= 0 && weight[i] >= 0.5f && cs[cells.find(area_key[i])].removed >= kMinHullCellPoints)
      front_pts[static_cast<std::size_t>(point_region[i])].push_back(B[i]);
  std::vector<int> new_vox_region(new_vox.size(), -1);
  for (std::size_t n = 0; n < new_idx.size(); ++n) {
    if (in_before[new_vox_of[n]]) continue;
    if (new_vox_region[new_vox_of[n]] < 0) new_vox_region[new_vox_of[n]] = new_region[n];
    back_pts[static_cast<std::size_t>(new_region[n])].push_back(A[new_idx[n]]);
  }
  std::size_t new_voxels = 0;
  auto leafIndex = [](std::uint64_t key) {
    std::int64_t i, j, k;
    VoxelKey::unpack(key, i, j, k);
    return Eigen::Vector3i(static_cast<int>(i), static_cast<int>(j), static_cast<int>(k));
  };
  for (std::uint32_t v = 0; v < new_vox.size(); ++v)
    if (const int r = new_vox_region[v]; r >= 0) {
      ++new_voxels;
      ++R.regions[static_cast<std::size_t>(r)].new_voxels;
      R.new_leaves.push_back(leafIndex(new_vox.key(v)));
    }
  for (std::uint32_t v = 0; v < vs.size(); ++v)
    if (vs[v].region >= 0) R.removed_leaves.push_back(leafIndex(vox.key(v)));
  std::size_t core_voxels = 0;
  for (const auto& rc : region_core) core_voxels += rc.size();
  R.changed_voxels = core_voxels + new_voxels;
  R.stages_ms["xor"] = msSince(t);

  // 6. 2.5D volume: both surfaces rasterized on the plane; per cell the mean height along the normal before
  // minus after, times the cell area, over the region's footprint grown into its sub-threshold margin.
  // An excavation thins out toward its rim (a dig's profile d (1 - (r/R)^2)^2 is shallower than the 6 mm
  // see-through tolerance over its outer 30 % of radius, 12-25 % of its volume), so the footprint of the
  // demolished leaves misses that volume. Rings of cells around the footprint join while their mean height
  // difference is significantly positive (> 3 standard errors of the ring's cell differences): unchanged
  // wall has a zero mean and stops the growth within a ring or two. Growth is bounded by half the region's
  // equivalent radius (the margin of a round dig is 0.41 times its detected radius).
  t = Clock::now();
  // Interpolated surface points of the occluded cells, which complete the hulls' two sheets. (The grown
  // margin's measured points do not: they widen merged regions' hulls across intact wall, +65 % concave.)
  std::vector<std::vector<Eigen::Vector3f>> margin_front(R.regions.size()), margin_back(R.regions.size());
  // Each region's 2.5D cells (with the grown margin and the filled cells): heights before and after along
  // the normal, for the alpha shape.
  std::vector<std::unordered_map<std::uint64_t, std::pair<double, double>>> footprint25(R.regions.size());
  std::vector<std::optional<std::pair<Level, Eigen::Vector3d>>> relevel_of(R.regions.size());
  std::optional<PlaneBasis> relevel_basis;
  if (!R.regions.empty()) {
    const PlaneGrid g25(wall, P.cell_25d_m);
    FlatIndex c25(1024);
    std::vector<Cell25> cells25;
    std::vector<int> grow_layers(R.regions.size(), 0);
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    double max_margin_m = 0.0;
    for (std::size_t r = 0; r < R.regions.size(); ++r) {
      const double radius_m = std::sqrt(R.regions[r].area_m2 / M_PI);
      grow_layers[r] = std::max(2, static_cast<int>(0.5 * radius_m / P.cell_25d_m));
      max_margin_m = std::max(max_margin_m, (grow_layers[r] + 1 + (P.relevel ? P.relevel_ring_cells : 0)) * P.cell_25d_m);
      for (const auto* sheet : {&front_pts[r], &back_pts[r]})
        for (const auto& p : *sheet) {
          const Eigen::Vector2d st = g25.basis.coords(p.cast<double>());
          lo = lo.cwiseMin(st), hi = hi.cwiseMax(st);
        }
    }
    lo.array() -= max_margin_m, hi.array() += max_margin_m;
    // A 3D box first (float comparisons), then the plane coordinates: most of the frame is far away.
    Eigen::Vector3f box_lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), box_hi = -box_lo;
    for (std::size_t r = 0; r < R.regions.size(); ++r)
      for (const auto* sheet : {&front_pts[r], &back_pts[r]})
        for (const auto& p : *sheet) box_lo = box_lo.cwiseMin(p), box_hi = box_hi.cwiseMax(p);
    // The sheets span the region's depth already; the margin adds its lateral extent, and as much again
    // in depth for a plane tilted up to 45 degrees to the camera axes.
    box_lo.array() -= static_cast<float>(2.0 * max_margin_m + P.voxel_m);
    box_hi.array() += static_cast<float>(2.0 * max_margin_m + P.voxel_m);
    auto inBox = [&](const Eigen::Vector3f& p) {
      if (!(p.x() >= box_lo.x() && p.y() >= box_lo.y() && p.z() >= box_lo.z() && p.x() <= box_hi.x() &&
            p.y() <= box_hi.y() && p.z() <= box_hi.z()))
        return false;
      const Eigen::Vector2d st = g25.basis.coords(p.cast<double>());
      return st.x() >= lo.x() && st.y() >= lo.y() && st.x() <= hi.x() && st.y() <= hi.y();
    };
    // Obstacles in front of the wall (tubes: their visible surface is at least one radius, >= 1.25 cm, in
    // front) are not wall: excavation only ever removes material, so a wall point is never in front of the
    // plane by more than the noise tolerance. Cells they occlude are filled below.
    auto obstacle = [&](const Eigen::Vector3f& p, const Rigid& T_sensor_common) {
      return wall.signedDistance(p.cast<double>()) > tolerance((T_sensor_common * p).z());
    };
    auto cellOf = [&](const Eigen::Vector3f& p) {
      const std::uint32_t c = c25.insert(g25.key(p));
      if (c == cells25.size()) cells25.emplace_back();
      return c;
    };
    for (std::size_t r = 0; r < R.regions.size(); ++r)
      for (const auto* sheet : {&front_pts[r], &back_pts[r]})
        for (const auto& p : *sheet) {
          auto& cell = cells25[cellOf(p)];
          if (cell.region < 0) cell.region = static_cast<int>(r);
        }
    // Before points the after frame sees through, sees something in front of, or (shadow inference) would
    // have read: their cells are not unchanged wall, and cannot level the after surface.
    for (std::size_t i = 0; i < B.size(); ++i) {
      const bool height = status[i] == Visibility::Kept || status[i] == Visibility::SeenThrough;
      const bool changed = status[i] != Visibility::Kept && (status[i] == Visibility::SeenThrough ||
                                                             status[i] == Visibility::Hidden || weight[i] > 0.0f);
      if (!(height || changed) || background[i] || !inBox(B[i]) || obstacle(B[i], Tb_inv)) continue;
      const std::uint32_t c = cellOf(B[i]);
      cells25[c].changed += changed;
      if (!height) continue;
      cells25[c].hb += wall.signedDistance(B[i].cast<double>());
      ++cells25[c].nb;
    }
    for (std::size_t j = 0; j < A.size(); ++j) {
      if (!finite(A[j]) || !inBox(A[j]) || obstacle(A[j], Ta_inv)) continue;
      const double h = wall.signedDistance(A[j].cast<double>());
      if (h < -P.max_depth_m) continue;
      const std::uint32_t c = cellOf(A[j]);
      cells25[c].ha += h;
      ++cells25[c].na;
    }
    const std::int64_t i_lo = static_cast<std::int64_t>(std::floor(lo.x() / P.cell_25d_m));
    const std::int64_t i_hi = static_cast<std::int64_t>(std::floor(hi.x() / P.cell_25d_m));
    const std::int64_t j_lo = static_cast<std::int64_t>(std::floor(lo.y() / P.cell_25d_m));
    const std::int64_t j_hi = static_cast<std::int64_t>(std::floor(hi.y() / P.cell_25d_m));
    auto cellCentre = [&](std::uint64_t key) {
      std::int64_t i, j;
      CellKey::unpack(key, i, j);
      return Eigen::Vector2d((static_cast<double>(i) + 0.5) * P.cell_25d_m, (static_cast<double>(j) + 0.5) * P.cell_25d_m);
    };
    // Re-levelling. The relative pose of the two frames is registered, not known: the propagator's is off
    // by up to ~1.5 mm along the view between excavation frames, and a wide dig ~1 cm deep is its area times
    // its mean depth, so 1 mm along the normal is ~10 % of its volume. On intact wall the two surfaces must
    // coincide, so a plane fitted to their height differences on a ring of unchanged cells around the region
    // (outside the farthest its sub-threshold margin may grow, away from every other region, every before
    // point there confirmed by the after surface) measures that error where the region is, and is removed
    // from the after heights before differencing (offset and tilt: a rotation error tilts the difference).
    std::vector<Level> level(R.regions.size());
    std::vector<char> levelled(R.regions.size(), 0);
    if (P.relevel) {
      const std::int64_t ni = i_hi - i_lo + 1, nj = j_hi - j_lo + 1;
      const std::size_t dense = static_cast<std::size_t>(ni * nj);
      auto denseOf = [&](std::uint64_t key, std::size_t& d) {
        std::int64_t i, j;
        CellKey::unpack(key, i, j);
        if (i < i_lo || i > i_hi || j < j_lo || j > j_hi) return false;
        d = static_cast<std::size_t>((j - j_lo) * ni + (i - i_lo));
        return true;
      };
      // 8-connected BFS from a region's cells to `depth` layers; calls visit(dense index, layer).
      constexpr std::uint16_t kFar = std::numeric_limits<std::uint16_t>::max();
      std::vector<std::uint16_t> dist(dense, kFar);
      std::vector<std::vector<std::size_t>> seeds(R.regions.size());
      for (std::uint32_t c = 0; c < cells25.size(); ++c) {
        std::size_t d;
        if (cells25[c].region >= 0 && denseOf(c25.key(c), d)) seeds[static_cast<std::size_t>(cells25[c].region)].push_back(d);
      }
      auto bfs = [&](std::size_t r, int depth, auto&& visit) {
        std::vector<std::size_t> touched, layer_cells = seeds[r], next;
        for (auto d : layer_cells)
          if (dist[d] == kFar) dist[d] = 0, touched.push_back(d);
        for (int layer = 1; layer <= depth && !layer_cells.empty(); ++layer) {
          next.clear();
          for (auto d : layer_cells) {
            const std::int64_t i = static_cast<std::int64_t>(d) % ni, j = static_cast<std::int64_t>(d) / ni;
            for (int dj = -1; dj <= 1; ++dj)
              for (int di = -1; di <= 1; ++di) {
                const std::int64_t x = i + di, y = j + dj;
                if (x < 0 || y < 0 || x >= ni || y >= nj) continue;
                const std::size_t e = static_cast<std::size_t>(y * ni + x);
                if (dist[e] != kFar) continue;
                dist[e] = static_cast<std::uint16_t>(layer);
                touched.push_back(e);
                next.push_back(e);
                visit(e, layer);
              }
          }
          layer_cells.swap(next);
        }
        for (auto d : touched) dist[d] = kFar;
      };
      // Cells any region's margin may reach are not intact wall for anyone's ring.
      std::vector<char> near_region(dense, 0);
      for (std::size_t r = 0; r < R.regions.size(); ++r) {
        for (auto d : seeds[r]) near_region[d] = 1;
        bfs(r, grow_layers[r] + 1, [&](std::size_t e, int) { near_region[e] = 1; });
      }
      for (std::size_t r = 0; r < R.regions.size(); ++r) {
        auto& reg = R.regions[r];
        if (seeds[r].empty()) {
          reg.relevel = Relevel::TooSmall;
          continue;
        }
        Eigen::Vector2d c0 = Eigen::Vector2d::Zero();
        for (auto d : seeds[r])
          c0 += Eigen::Vector2d((static_cast<double>(static_cast<std::int64_t>(d) % ni + i_lo) + 0.5) * P.cell_25d_m,
                                (static_cast<double>(static_cast<std::int64_t>(d) / ni + j_lo) + 0.5) * P.cell_25d_m);
        c0 /= static_cast<double>(seeds[r].size());
        std::vector<Eigen::Vector3d> ring;
        std::array<int, 8> sectors{};
        bfs(r, grow_layers[r] + 1 + P.relevel_ring_cells, [&](std::size_t e, int) {
          if (near_region[e]) return;
          const std::int64_t i = static_cast<std::int64_t>(e) % ni + i_lo, j = static_cast<std::int64_t>(e) / ni + j_lo;
          const std::uint32_t c = c25.find(CellKey::pack(i, j));
          if (c == FlatIndex::kNone) return;
          const Cell25& cell = cells25[c];
          if (cell.nb < 2 || cell.na < 2 || cell.changed || cell.region >= 0) return;
          const Eigen::Vector2d st = cellCentre(c25.key(c));
          ring.emplace_back(st.x(), st.y(), cell.hb / cell.nb - cell.ha / cell.na);
          const double ang = std::atan2(st.y() - c0.y(), st.x() - c0.x());
          ++sectors[static_cast<std::size_t>(std::clamp(static_cast<int>(std::floor((ang + M_PI) / (M_PI / 4))), 0, 7))];
        });
        if (ring.size() < static_cast<std::size_t>(P.min_relevel_cells)) {
          reg.relevel = Relevel::TooSmall;
          reg.relevel_cells = ring.size();
          continue;
        }
        // A tilt needs the ring around the region: at least 6 of 8 directions, each with a few cells.
        const std::size_t per_sector = std::max<std::size_t>(3, ring.size() / 64);
        int covered = 0;
        for (int n : sectors) covered += static_cast<std::size_t>(n) >= per_sector;
        const bool tilt = covered >= 6;
        double rms = 0;
        reg.relevel_cells = fitLevel(ring, tilt, c0.x(), c0.y(), level[r], rms);
        reg.relevel_rms_m = rms;
        reg.relevel_offset_m = level[r].a;
        reg.relevel_tilt = std::hypot(level[r].b, level[r].c);
        // The correction is a registration error, which the see-through test tolerates: one larger than its
        // tolerance anywhere over the region means the ring is not intact wall (or the poses are lost).
        double worst = 0;
        for (auto d : seeds[r]) {
          const double s = (static_cast<double>(static_cast<std::int64_t>(d) % ni + i_lo) + 0.5) * P.cell_25d_m;
          const double tt = (static_cast<double>(static_cast<std::int64_t>(d) / ni + j_lo) + 0.5) * P.cell_25d_m;
          worst = std::max(worst, std::abs(level[r].at(s, tt)));
        }
        const Eigen::Vector3f centre = g25.basis.point(c0.x(), c0.y()).cast<float>();
        if (worst > tolerance((Tb_inv * centre).z())) {
          reg.relevel = Relevel::Rejected;
          continue;
        }
        reg.relevel = tilt ? Relevel::Plane : Relevel::Offset;
        levelled[r] = 1;
        relevel_of[r] = std::make_pair(level[r], g25.basis.normal);
      }
      relevel_basis = g25.basis;
    }
    // The after height of a cell as region r's re-levelling corrects it, and the height difference.
    auto corrOf = [&](std::uint64_t key, int r) {
      if (r < 0 || !levelled[static_cast<std::size_t>(r)]) return 0.0;
      const Eigen::Vector2d st = cellCentre(key);
      return level[static_cast<std::size_t>(r)].at(st.x(), st.y());
    };
    auto haOf = [&](std::uint32_t ci, int r) { return cells25[ci].ha / cells25[ci].na + corrOf(c25.key(ci), r); };
    auto dhOf = [&](std::uint32_t ci, int r) { return cells25[ci].hb / cells25[ci].nb - haOf(ci, r); };
    // Ring growth, all regions in step (deterministic: region order, then ring order).
    std::vector<std::vector<std::uint32_t>> frontier(R.regions.size());
    for (std::uint32_t c = 0; c < cells25.size(); ++c)
      if (cells25[c].region >= 0) frontier[static_cast<std::size_t>(cells25[c].region)].push_back(c);
    for (std::size_t r = 0; r < R.regions.size(); ++r) {
      for (int layer = 0; layer < grow_layers[r] && !frontier[r].empty(); ++layer) {
        std::vector<std::uint32_t> ring;
        for (const std::uint32_t c : frontier[r]) {
          std::int64_t ci, cj;
          CellKey::unpack(c25.key(c), ci, cj);
          for (int di = -1; di <= 1; ++di)
            for (int dj = -1; dj <= 1; ++dj) {
              const std::uint32_t n = c25.find(CellKey::pack(ci + di, cj + dj));
              if (n == FlatIndex::kNone || cells25[n].region >= 0 || !cells25[n].nb || !cells25[n].na) continue;
              cells25[n].region = static_cast<int>(r);  // tentatively
              ring.push_back(n);
            }
        }
        if (ring.size() < 3) {
          for (auto n : ring) cells25[n].region = -1;
          break;
        }
        double sum = 0, sum2 = 0;
        for (auto n : ring) {
          const double dh = dhOf(n, static_cast<int>(r));
          sum += dh, sum2 += dh * dh;
        }
        const double k = static_cast<double>(ring.size());
        const double mean = sum / k, se = std::sqrt(std::max(0.0, sum2 / k - mean * mean) / k);
        if (!(mean > 3.0 * se)) {
          for (auto n : ring) cells25[n].region = -1;
          break;
        }
        frontier[r].swap(ring);
      }
    }
    // Occlusion fill: the wall behind an obstacle (and in its projector shadow) is seen by neither frame,
    // and the paper's tubes cross the middle of most digs, where they are deepest (-30 % at excavation
    // step 1 without the fill). A run of cells without data in both frames, at most max_fill_gap_m long
    // between cells of a region along a row or a column, gets both heights interpolated linearly from the
    // run's two ends (the mean of the row and the column interpolation where both exist).
    struct Fill {
      double hb = 0, ha = 0;
      int n = 0, region = -1;
    };
    std::map<std::uint64_t, Fill> fill;  // ordered: deterministic
    const int max_gap = std::max(1, static_cast<int>(std::lround(P.max_fill_gap_m / P.cell_25d_m)));
    auto regionCell = [&](std::int64_t i, std::int64_t j) {
      const std::uint32_t c = c25.find(CellKey::pack(i, j));
      return c != FlatIndex::kNone && cells25[c].region >= 0 && cells25[c].nb && cells25[c].na ? c : FlatIndex::kNone;
    };
    auto hasData = [&](std::int64_t i, std::int64_t j) {
      const std::uint32_t c = c25.find(CellKey::pack(i, j));
      return c != FlatIndex::kNone && cells25[c].nb && cells25[c].na;
    };
    auto scan = [&](bool rows) {
      const std::int64_t a0 = rows ? j_lo : i_lo, a1 = rows ? j_hi : i_hi;
      const std::int64_t b0 = rows ? i_lo : j_lo, b1 = rows ? i_hi : j_hi;
      for (std::int64_t a = a0; a <= a1; ++a) {
        std::uint32_t last = FlatIndex::kNone;
        std::int64_t last_b = 0;
        for (std::int64_t b = b0; b <= b1; ++b) {
          const std::int64_t i = rows ? b : a, j = rows ? a : b;
          const std::uint32_t c = regionCell(i, j);
          if (c != FlatIndex::kNone) {
            const std::int64_t gap = b - last_b - 1;
            if (last != FlatIndex::kNone && gap > 0 && gap <= max_gap) {
              const Cell25 &e0 = cells25[last], &e1 = cells25[c];
              // Slopes (per cell) at the run's ends from the cells two beyond them (one if that has no data,
              // flat if neither): a crater's floor is curved, deepest where the tubes cross it, and a chord
              // across the occluded middle of d (1 - (r/R)^2)^2 misses ~10 % of the crater's volume.
              // (After heights re-levelled by the end cell's region.)
              auto slope = [&](std::int64_t at, int dir, std::uint32_t end, bool before) {
                const int rg = cells25[end].region;
                for (int k : {2, 1}) {
                  const std::int64_t o = at + dir * k;
                  const std::uint32_t n = c25.find(rows ? CellKey::pack(o, a) : CellKey::pack(a, o));
                  if (n == FlatIndex::kNone || !cells25[n].nb || !cells25[n].na) continue;
                  const double h_end = before ? cells25[end].hb / cells25[end].nb : haOf(end, rg);
                  const double h_n = before ? cells25[n].hb / cells25[n].nb : haOf(n, rg);
                  return dir * (h_n - h_end) / k;
                }
                return 0.0;
              };
              const double L = static_cast<double>(b - last_b);
              const double sb0 = slope(last_b, -1, last, true), sb1 = slope(b, 1, c, true);
              const double sa0 = slope(last_b, -1, last, false), sa1 = slope(b, 1, c, false);
              // Cubic Hermite between the ends (values and slopes).
              auto hermite = [&](double p0, double s0, double p1, double s1, double w) {
                const double w2 = w * w, w3 = w2 * w;
                return (2 * w3 - 3 * w2 + 1) * p0 + (w3 - 2 * w2 + w) * L * s0 + (-2 * w3 + 3 * w2) * p1 + (w3 - w2) * L * s1;
              };
              for (std::int64_t k = last_b + 1; k < b; ++k) {
                const double w = static_cast<double>(k - last_b) / L;
                auto& f = fill[rows ? CellKey::pack(k, a) : CellKey::pack(a, k)];
                f.hb += hermite(e0.hb / e0.nb, sb0, e1.hb / e1.nb, sb1, w);
                f.ha += hermite(haOf(last, e0.region), sa0, haOf(c, e1.region), sa1, w);
                ++f.n;
                if (f.region < 0) f.region = e0.region;
              }
            }
            last = c, last_b = b;
          } else if (hasData(i, j)) {
            last = FlatIndex::kNone;  // data outside every region breaks the run: that wall is intact
          }
        }
      }
    };
    scan(true);
    scan(false);
    const double a25 = P.cell_25d_m * P.cell_25d_m;
    for (const auto& [key, f] : fill) {
      std::int64_t i, j;
      CellKey::unpack(key, i, j);
      const double hb = f.hb / f.n, ha = f.ha / f.n;
      auto& reg = R.regions[static_cast<std::size_t>(f.region)];
      reg.volume_25d_m3 += a25 * (hb - ha);
      reg.max_depth_m = std::max(reg.max_depth_m, hb - ha);
      footprint25[static_cast<std::size_t>(f.region)][key] = {hb, ha};
      const Eigen::Vector3d centre = g25.basis.point((static_cast<double>(i) + 0.5) * P.cell_25d_m, (static_cast<double>(j) + 0.5) * P.cell_25d_m);
      margin_front[static_cast<std::size_t>(f.region)].push_back((centre + hb * g25.basis.normal).cast<float>());
      margin_back[static_cast<std::size_t>(f.region)].push_back((centre + ha * g25.basis.normal).cast<float>());
    }
    for (std::uint32_t ci = 0; ci < cells25.size(); ++ci) {
      const auto& c = cells25[ci];
      if (c.region < 0 || !c.nb || !c.na) continue;
      const double dh = dhOf(ci, c.region);
      footprint25[static_cast<std::size_t>(c.region)][c25.key(ci)] = {c.hb / c.nb, haOf(ci, c.region)};
      auto& reg = R.regions[static_cast<std::size_t>(c.region)];
      reg.volume_25d_m3 += a25 * dh;
      reg.max_depth_m = std::max(reg.max_depth_m, dh);
    }
  }
  // The re-levelling moves the new (back) sheet as it moved the after heights, so that the hulls enclose
  // the same solid as the 2.5D volume (the interpolated points already carry it).
  for (std::size_t r = 0; r < R.regions.size(); ++r) {
    if (!relevel_of[r]) continue;
    const auto& L = relevel_of[r]->first;
    const Eigen::Vector3f n = relevel_of[r]->second.cast<float>();
    for (auto& p : back_pts[r]) {
      const Eigen::Vector2d st = relevel_basis->coords(p.cast<double>());
      p += static_cast<float>(L.at(st.x(), st.y())) * n;
    }
  }
  for (std::size_t r = 0; r < R.regions.size(); ++r) {
    front_pts[r].insert(front_pts[r].end(), margin_front[r].begin(), margin_front[r].end());
    back_pts[r].insert(back_pts[r].end(), margin_back[r].begin(), margin_back[r].end());
  }
  R.stages_ms["volume_25d"] = msSince(t);

  // 7. Hulls, per region (one hull over separate craters would span the intact wall between them).
  t = Clock::now();
  for (std::size_t r = 0; r < R.regions.size(); ++r) {
    auto& reg = R.regions[r];
    R.volume_25d_m3 += reg.volume_25d_m3;
    reg.hull_points = front_pts[r].size() + back_pts[r].size();
    R.xor_points.insert(R.xor_points.end(), front_pts[r].begin(), front_pts[r].end());
    R.xor_points.insert(R.xor_points.end(), back_pts[r].begin(), back_pts[r].end());
    if (P.hull == HullMode::None) continue;
    std::vector<Eigen::Vector3f> sheets;
    for (const auto* sheet : {&front_pts[r], &back_pts[r]})
      for (const auto& p : smoothSheet(*sheet, pgrid.basis, P.voxel_m, P.noise_coeff_per_m)) sheets.push_back(p.cast<float>());
    const auto pts = capPoints(sheets, P.max_hull_points, P.voxel_m);
    const auto alpha_pts = capPoints(sheets, P.max_alpha_points, P.voxel_m);
    if (P.hull == HullMode::Convex || P.hull == HullMode::Both) {
      reg.volume_convex_m3 = convexHullVolume(pts).volume_m3;
      R.volume_convex_m3 += reg.volume_convex_m3;
    }
    if (P.hull == HullMode::Concave || P.hull == HullMode::Both) {
      // Automatic alpha: at least the smallest alpha that makes one solid (CGAL's optimal alpha), and at
      // least a ball reaching from the removed surface half-way to the back plus a leaf, because the empty
      // Delaunay spheres squeezed between the two surfaces have a radius of half the excavation depth.
      const double r_fill = 0.5 * reg.max_depth_m + P.voxel_m;
      const PlaneGrid g25(wall, P.cell_25d_m);
      const auto a = alphaShapeVolume(alpha_pts, P.alpha_m2, r_fill * r_fill, [&](const Eigen::Vector3d& m) {
        const auto it = footprint25[r].find(g25.key(m.cast<float>()));
        if (it == footprint25[r].end()) return false;
        const double h = wall.signedDistance(m), tol = tolerance(static_cast<float>((Tb_inv * m.cast<float>()).z()));
        return h <= it->second.first + tol && h >= it->second.second - tol;
      });
      reg.volume_concave_m3 = a.volume_m3;
      reg.alpha_m2 = a.alpha_m2;
      R.volume_concave_m3 += reg.volume_concave_m3;
    }
  }
  R.stages_ms["hulls"] = msSince(t);

  R.status = R.regions.empty() ? DiffResult::Status::NoChange : DiffResult::Status::Ok;
  R.time_ms = msSince(t_start);
  return R;
}

}  // namespace demoseg::change
