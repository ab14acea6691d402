#include "demoseg/segmentation/classify.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "demoseg/core/error.hpp"

namespace demoseg {

double obstacleMargin(double z, const ClassifyParams& p, const DepthNoiseModel& noise) {
  const double s = noise.sigma(z);
  return p.k_sigma * std::sqrt(s * s + p.plane_sigma_m * p.plane_sigma_m);
}

namespace {

// The region test of every pixel against the wall polygon, in O(1): D(q) = max over edges of the outward
// distance to the edge's line is what WallRegion::contains() compares with the margin, and it is
// 1-Lipschitz, so a grid of its values at cell centres decides every query farther than half a cell
// diagonal from the threshold; only the thin band around the polygon's (grown or shrunk) outline is tested
// exactly.
class RegionField {
 public:
  RegionField() = default;
  RegionField(const WallRegion& region, double max_margin_m) : polygon_(region.polygon), margin_(max_margin_m) {
    const auto& poly = region.polygon;
    if (poly.size() < 3) return;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d e = poly[(i + 1) % poly.size()] - poly[i];
      const double len = e.norm();
      if (len <= 0) continue;
      const Eigen::Vector2d out(e.y() / len, -e.x() / len);  // outward for a counter-clockwise polygon
      edges_.push_back({static_cast<float>(out.x()), static_cast<float>(out.y()), static_cast<float>(out.dot(poly[i]))});
    }
    if (edges_.empty()) return;
    Eigen::Vector2d lo = poly[0], hi = poly[0];
    for (const auto& q : poly) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    const double pad = std::max(0.0, max_margin_m) + 0.05;
    lo.array() -= pad;
    hi.array() += pad;
    const Eigen::Vector2d size = hi - lo;
    // 5 mm cells: building costs cells x edges (~1.5 M for a 2 x 1.5 m grid), but it happens only when the
    // polygon changes (the propagator grows it only by points beyond the noise); at 2 cm a fifth of the
    // frame's pixels fell in the undecided band around the outlines and took the loop over every edge.
    cell_ = std::max({0.005, size.x() / 1024.0, size.y() / 1024.0});
    gw_ = static_cast<int>(std::ceil(size.x() / cell_));
    gh_ = static_cast<int>(std::ceil(size.y() / cell_));
    gwf_ = static_cast<float>(gw_);
    ghf_ = static_cast<float>(gh_);
    x0_ = static_cast<float>(lo.x());
    y0_ = static_cast<float>(lo.y());
    inv_cell_ = static_cast<float>(1.0 / cell_);
    half_diag_ = static_cast<float>(cell_ * std::sqrt(0.5)) * 1.0001f;
    field_.resize(static_cast<std::size_t>(gw_) * gh_);
    for (int j = 0; j < gh_; ++j)
      for (int i = 0; i < gw_; ++i)
        field_[static_cast<std::size_t>(j) * gw_ + i] =
            exact(x0_ + static_cast<float>((i + 0.5) * cell_), y0_ + static_cast<float>((j + 0.5) * cell_));
    usable_ = true;
  }
  bool usable() const { return usable_; }
  /// Whether this field was built for `region`'s polygon (it lives in plane coordinates, so the frame the
  /// region is expressed in does not matter) and margin.
  bool builtFor(const WallRegion& region, double max_margin_m) const {
    return region.polygon == polygon_ && max_margin_m == margin_;
  }
  /// Same answer as WallRegion::contains(q, margin).
  bool contains(float x, float y, float margin) const {
    const float fi = (x - x0_) * inv_cell_, fj = (y - y0_) * inv_cell_;
    // One branch for the four bounds (& not &&), against float bounds: no int-to-float conversion per call.
    if ((fi >= 0.0f) & (fj >= 0.0f) & (fi < gwf_) & (fj < ghf_)) {
      const float d = field_[static_cast<std::size_t>(fj) * gw_ + static_cast<std::size_t>(fi)];
      if (d + half_diag_ <= margin) return true;
      if (d - half_diag_ > margin) return false;
    }
    return exact(x, y) <= margin;
  }

 private:
  struct Edge {
    float nx, ny, c;
  };
  float exact(float x, float y) const {
    float d = -1e30f;
    for (const Edge& e : edges_) d = std::max(d, e.nx * x + e.ny * y - e.c);
    return d;
  }
  std::vector<Eigen::Vector2d> polygon_;
  double margin_ = 0;
  std::vector<Edge> edges_;
  std::vector<float> field_;
  double cell_ = 1;
  int gw_ = 0, gh_ = 0;
  float gwf_ = 0, ghf_ = 0;
  float x0_ = 0, y0_ = 0, inv_cell_ = 1, half_diag_ = 0;
  bool usable_ = false;
};

}  // namespace

LabelImage classifyPoints(const ScanView& view, const Plane& plane, const WallRegion* region,
                          const ClassifyParams& p, const DepthNoiseModel& noise, ClassifyStats* stats) {
  if (p.threads < 1) throw ParameterError("ClassifyParams: threads must be >= 1");
  const int W = view.width(), H = view.height();
  LabelImage labels(W, H, 1, kNoReading);
  const Eigen::Vector3f n = plane.normal().cast<float>();
  const float d = static_cast<float>(plane.d());
  // margin(z)^2 = k^2 (sigma(z)^2 + plane_sigma^2), with sigma(z)^2 = c z^4 for the Kinect model (axial
  // noise and disparity quantization both grow like z^2): compared squared, no root per pixel.
  const float c4 = static_cast<float>(noise.sigma(1.0) * noise.sigma(1.0));
  const float k2 = static_cast<float>(p.k_sigma * p.k_sigma), ps2 = static_cast<float>(p.plane_sigma_m * p.plane_sigma_m);
  const float max_depth = static_cast<float>(p.max_wall_depth_m), max_height = static_cast<float>(p.max_obstacle_height_m);
  // A propagated region keeps its polygon from frame to frame (only its frame moves): the field is reused.
  thread_local RegionField cached;
  const double max_margin = std::max(p.wall_region_margin_m, p.obstacle_region_margin_m);
  if (region && !cached.builtFor(*region, max_margin)) cached = RegionField(*region, max_margin);
  const RegionField& field = cached;
  const bool use_region = region != nullptr;
  const float m_obst = static_cast<float>(p.obstacle_region_margin_m), m_wall = static_cast<float>(p.wall_region_margin_m);
  Eigen::Vector3f e1 = Eigen::Vector3f::Zero(), e2 = Eigen::Vector3f::Zero();
  float o1 = 0, o2 = 0;
  if (region) {
    e1 = region->frame.e1.cast<float>();
    e2 = region->frame.e2.cast<float>();
    o1 = static_cast<float>(region->frame.e1.dot(region->frame.origin));
    o2 = static_cast<float>(region->frame.e2.dot(region->frame.origin));
  }
  std::size_t n_wall = 0, n_obst = 0, n_other = 0;
#pragma omp parallel for schedule(static) num_threads(p.threads) if (p.threads > 1) reduction(+ : n_wall, n_obst, n_other)
  for (int v = 0; v < H; ++v) {
    const Eigen::Vector3f* row = view.points.data() + static_cast<std::size_t>(v) * W;
    std::uint8_t* out = labels.data.data() + static_cast<std::size_t>(v) * W;
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3f& x = row[u];
      if (!ScanView::valid(x)) continue;
      const float h = n.dot(x) + d;
      std::uint8_t l = kWall;
      if (h < -max_depth) {
        l = kOther;
      } else if (h > 0) {
        const float z2 = x.z() * x.z();
        if (h * h > k2 * (c4 * z2 * z2 + ps2)) l = h > max_height ? kOther : kObstacle;
      }
      if (l != kOther && use_region) {
        const bool inside = field.usable() &&
                            field.contains(e1.dot(x) - o1, e2.dot(x) - o2, l == kObstacle ? m_obst : m_wall);
        if (!inside) l = kOther;
      }
      out[u] = l;
      n_wall += l == kWall;
      n_obst += l == kObstacle;
      n_other += l == kOther;
    }
  }
  if (p.remove_isolated) {
    // An obstacle pixel with no obstacle among its 8 neighbours (in the labels before this pass) is noise.
    std::vector<std::size_t> isolated;
    for (int v = 0; v < H; ++v) {
      const std::uint8_t* row = labels.data.data() + static_cast<std::size_t>(v) * W;
      // Obstacle pixels are a few percent of a frame: memchr skips the rest at memory speed.
      for (const std::uint8_t* q = row; (q = static_cast<const std::uint8_t*>(std::memchr(q, kObstacle, row + W - q)));
           ++q) {
        const int u = static_cast<int>(q - row);
        bool alone = true;
        for (int dv = -1; dv <= 1 && alone; ++dv)
          for (int du = -1; du <= 1 && alone; ++du)
            if ((du || dv) && u + du >= 0 && u + du < W && v + dv >= 0 && v + dv < H)
              alone = labels.at(u + du, v + dv) != kObstacle;
        if (alone) isolated.push_back(static_cast<std::size_t>(v) * W + u);
      }
    }
    for (std::size_t i : isolated) labels.data[i] = kWall;
    n_obst -= isolated.size();
    n_wall += isolated.size();
  }
  if (stats) {
    stats->wall = n_wall;
    stats->obstacle = n_obst;
    stats->other = n_other;
    stats->invalid = labels.data.size() - n_wall - n_obst - n_other;
  }
  return labels;
}

}  // namespace demoseg
