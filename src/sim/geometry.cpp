#include "demoseg/sim/geometry.hpp"

#include <algorithm>
#include <cmath>

#include "demoseg/core/error.hpp"

namespace demoseg::sim {
namespace {

// Boxes larger than this (floor, room walls) are not worth indexing: every camera ray may meet them anyway.
constexpr double kGridBoxMaxSize_m = 0.25;
// Ray-march step bounds for height fields, metres along the ray. The Lipschitz step never crosses the
// surface; the floor keeps marching fast near it (bisection then finishes), the ceiling guards round-off.
constexpr double kMarchMinStep_m = 1e-4;
constexpr double kMarchMaxStep_m = 0.005;

}  // namespace

// ---- primitives --------------------------------------------------------------------------------------------

bool intersectBox(const Box& b, const Ray& ray, double t_min, double t_max, double* t, Eigen::Vector3d* n) {
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int axis = -1;
  for (int i = 0; i < 3; ++i) {
    const double o = ray.origin[i], d = ray.dir[i];
    if (std::abs(d) < 1e-15) {
      if (o < b.min[i] || o > b.max[i]) return false;
      continue;
    }
    double t0 = (b.min[i] - o) / d, t1 = (b.max[i] - o) / d;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      axis = i;
    }
    t_far = std::min(t_far, t1);
    if (t_near > t_far) return false;
  }
  // Entry hits only: callers start rays outside every box (cameras in free space, shadow rays offset off
  // their surface), so a ray that starts inside a box has no meaningful first surface.
  if (axis < 0 || t_near <= t_min || t_near >= t_max) return false;
  *t = t_near;
  *n = Eigen::Vector3d::Zero();
  (*n)[axis] = ray.dir[axis] > 0 ? -1.0 : 1.0;
  return true;
}

bool intersectCylinder(const Cylinder& c, const Ray& ray, double t_min, double t_max, double* t,
                       Eigen::Vector3d* n) {
  const Eigen::Vector3d& a = c.direction;
  const double half = 0.5 * c.length;
  const Eigen::Vector3d w = ray.origin - c.point;
  const double wa = w.dot(a), da = ray.dir.dot(a);
  const Eigen::Vector3d wp = w - wa * a, dp = ray.dir - da * a;
  double best = t_max;
  bool found = false;
  const double A = dp.squaredNorm();
  if (A > 1e-18) {
    const double B = 2.0 * wp.dot(dp), C = wp.squaredNorm() - c.radius * c.radius;
    const double disc = B * B - 4.0 * A * C;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      // Numerically stable roots (no cancellation between -B and sq).
      const double q = -0.5 * (B + (B >= 0 ? sq : -sq));
      double r0 = q / A, r1 = q != 0 ? C / q : r0;
      if (r0 > r1) std::swap(r0, r1);
      for (double r : {r0, r1}) {
        if (r <= t_min || r >= best) continue;
        if (std::abs(wa + r * da) > half) continue;
        best = r;
        *n = (wp + r * dp) / c.radius;
        found = true;
        break;
      }
    }
  }
  if (std::abs(da) > 1e-15) {
    for (double s : {-half, half}) {
      const double r = (s - wa) / da;
      if (r <= t_min || r >= best) continue;
      if ((wp + r * dp).squaredNorm() > c.radius * c.radius) continue;
      best = r;
      *n = s > 0 ? a : Eigen::Vector3d(-a);
      found = true;
    }
  }
  if (found) *t = best;
  return found;
}

double HeightFieldWall::depthAt(double x, double y) const {
  if (nx < 2 || ny < 2) return 0.0;
  const double gx = (x - grid_x0) / cell_m, gy = (y - grid_y0) / cell_m;
  if (!(gx >= 0 && gy >= 0 && gx <= nx - 1 && gy <= ny - 1)) return 0.0;
  const int i = std::min(static_cast<int>(gx), nx - 2), j = std::min(static_cast<int>(gy), ny - 2);
  const double fx = gx - i, fy = gy - j;
  const double* r0 = &depth_m[static_cast<std::size_t>(j) * nx + i];
  const double* r1 = r0 + nx;
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

Eigen::Vector2d HeightFieldWall::gradientAt(double x, double y) const {
  const double e = cell_m;
  return {(depthAt(x + e, y) - depthAt(x - e, y)) / (2 * e), (depthAt(x, y + e) - depthAt(x, y - e)) / (2 * e)};
}

double HeightFieldWall::maxDepth() const {
  double m = 0.0;
  for (double d : depth_m) m = std::max(m, d);
  return m;
}

double HeightFieldWall::excavatedVolume() const {
  if (nx < 2 || ny < 2) return 0.0;
  // Integral of the bilinear interpolant = cell area x sum of node values with trapezoid weights
  // (1 inside, 1/2 on an edge, 1/4 at a corner). Summed row by row in a fixed order: deterministic.
  double sum = 0.0;
  for (int j = 0; j < ny; ++j) {
    const double wy = (j == 0 || j == ny - 1) ? 0.5 : 1.0;
    double row = 0.0;
    for (int i = 0; i < nx; ++i) {
      const double wx = (i == 0 || i == nx - 1) ? 0.5 : 1.0;
      row += wx * depth_m[static_cast<std::size_t>(j) * nx + i];
    }
    sum += wy * row;
  }
  return sum * cell_m * cell_m;
}

double HeightFieldWall::maxSlope() const {
  double gx = 0, gy = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double h = depth_m[static_cast<std::size_t>(j) * nx + i];
      if (i + 1 < nx) gx = std::max(gx, std::abs(depth_m[static_cast<std::size_t>(j) * nx + i + 1] - h));
      if (j + 1 < ny) gy = std::max(gy, std::abs(depth_m[static_cast<std::size_t>(j + 1) * nx + i] - h));
    }
  return std::hypot(gx, gy) / cell_m;
}

bool intersectHeightField(const HeightFieldWall& w, double max_depth_m, double max_slope, const Ray& ray,
                          double t_min, double t_max, double* t, Eigen::Vector3d* n) {
  const Eigen::Vector3d& o = ray.origin;
  const Eigen::Vector3d& d = ray.dir;
  // f(t) = z(t) - (z_front + h(x(t), y(t))): negative in the air in front of the surface, positive inside
  // the wall. Only the slab z_front <= z <= z_front + max_depth can hold a crossing.
  const auto f = [&](double tt) {
    const Eigen::Vector3d p = o + tt * d;
    return p.z() - w.z_front - w.depthAt(p.x(), p.y());
  };
  const double z0 = w.z_front, z1 = w.z_front + max_depth_m + 1e-9;
  double ts, te;
  if (d.z() > 1e-12) {
    ts = (z0 - o.z()) / d.z();
    te = (z1 - o.z()) / d.z();
  } else if (d.z() < -1e-12) {
    // Rays leaving the wall (shadow rays from inside a crater toward the projector) can meet a crater rim.
    ts = (z1 - o.z()) / d.z();
    te = (z0 - o.z()) / d.z();
  } else {
    if (o.z() < z0 || o.z() > z1) return false;
    ts = t_min;
    te = t_max;
  }
  ts = std::max(ts, t_min);
  te = std::min(te, t_max);
  if (ts > te) return false;
  const auto inside = [&](double tt) {
    const Eigen::Vector3d p = o + tt * d;
    return p.x() >= w.x_min && p.x() <= w.x_max && p.y() >= w.y_min && p.y() <= w.y_max;
  };
  double t_hit;
  if (f(ts) >= 0) {
    // Entering solid wall right where the ray enters the slab: the intact face, or a ray that starts in the
    // wall (then there is no first surface to report).
    if (ts <= t_min) return false;
    t_hit = ts;
  } else {
    // |df/dt| <= |d_z| + max_slope * |d_xy|, so a step of |f| / that rate cannot pass the surface.
    const double rate = std::abs(d.z()) + max_slope * std::hypot(d.x(), d.y()) + 1e-12;
    double lo = ts, hi = ts, f_hi = f(ts);
    bool bracketed = false;
    while (hi < te) {
      lo = hi;
      hi = std::min(hi + std::clamp(-f_hi / rate, kMarchMinStep_m, kMarchMaxStep_m), te);
      f_hi = f(hi);
      if (f_hi >= 0) {
        bracketed = true;
        break;
      }
    }
    if (!bracketed) return false;
    for (int it = 0; it < 40 && hi - lo > 1e-7; ++it) {
      const double mid = 0.5 * (lo + hi);
      (f(mid) >= 0 ? hi : lo) = mid;
    }
    t_hit = hi;
  }
  if (t_hit <= t_min || t_hit >= t_max || !inside(t_hit)) return false;
  const Eigen::Vector3d p = o + t_hit * d;
  const Eigen::Vector2d g = w.gradientAt(p.x(), p.y());
  // Surface z = z_front + h(x, y); its normal toward the air (the -z side) is (h_x, h_y, -1), normalized.
  *n = Eigen::Vector3d(g.x(), g.y(), -1.0).normalized();
  *t = t_hit;
  return true;
}

// ---- scene ---------------------------------------------------------------------------------------------------

void Scene::addBox(const Box& b) {
  if (!(b.min.array() < b.max.array()).all()) throw ParameterError("sim::Scene::addBox: box min must be < max");
  boxes_.push_back(b);
  built_ = false;
}

void Scene::addTube(const Tube& t) {
  if (!(t.cylinder.radius > 0 && t.cylinder.length > 0)) {
    throw ParameterError("sim::Scene::addTube: radius and length must be > 0");
  }
  Tube u = t;
  u.cylinder.direction.normalize();
  tubes_.push_back(u);
}

void Scene::build() {
  large_boxes_.clear();
  cells_.clear();
  std::vector<int> small;
  for (int i = 0; i < static_cast<int>(boxes_.size()); ++i) {
    const Eigen::Vector3d size = boxes_[i].max - boxes_[i].min;
    (size.maxCoeff() < kGridBoxMaxSize_m ? small : large_boxes_).push_back(i);
  }
  gnx_ = gny_ = 0;
  if (!small.empty()) {
    grid_min_ = boxes_[small[0]].min;
    grid_max_ = boxes_[small[0]].max;
    double sx = 0, sy = 0;
    for (int i : small) {
      grid_min_ = grid_min_.cwiseMin(boxes_[i].min);
      grid_max_ = grid_max_.cwiseMax(boxes_[i].max);
      sx += boxes_[i].max.x() - boxes_[i].min.x();
      sy += boxes_[i].max.y() - boxes_[i].min.y();
    }
    // Cells of about one box each: a near-perpendicular ray then meets 1 to 4 cells.
    cell_x_ = sx / small.size();
    cell_y_ = sy / small.size();
    gnx_ = std::max(1, static_cast<int>(std::ceil((grid_max_.x() - grid_min_.x()) / cell_x_)));
    gny_ = std::max(1, static_cast<int>(std::ceil((grid_max_.y() - grid_min_.y()) / cell_y_)));
    cells_.assign(static_cast<std::size_t>(gnx_) * gny_, {});
    const auto cellOf = [](double v, double v0, double c, int n) {
      return std::clamp(static_cast<int>(std::floor((v - v0) / c)), 0, n - 1);
    };
    for (int i : small) {
      const int i0 = cellOf(boxes_[i].min.x(), grid_min_.x(), cell_x_, gnx_);
      const int i1 = cellOf(boxes_[i].max.x(), grid_min_.x(), cell_x_, gnx_);
      const int j0 = cellOf(boxes_[i].min.y(), grid_min_.y(), cell_y_, gny_);
      const int j1 = cellOf(boxes_[i].max.y(), grid_min_.y(), cell_y_, gny_);
      for (int j = j0; j <= j1; ++j)
        for (int ii = i0; ii <= i1; ++ii) cells_[static_cast<std::size_t>(j) * gnx_ + ii].push_back(i);
    }
  }
  height_field_max_m_ = has_height_field_ ? height_field_.maxDepth() : 0.0;
  height_field_slope_ = has_height_field_ ? height_field_.maxSlope() : 0.0;
  built_ = true;
}

bool Scene::intersect(const Ray& ray, double t_min, double t_max, Hit* hit) const {
  return trace<false>(ray, t_min, t_max, hit);
}

bool Scene::occluded(const Ray& ray, double t_min, double t_max) const {
  return trace<true>(ray, t_min, t_max, nullptr);
}

template <bool AnyHit>
bool Scene::trace(const Ray& ray, double t_min, double t_max, Hit* hit) const {
  if (!built_) throw ParameterError("sim::Scene: build() must be called after adding primitives");
  double best = t_max, t;
  Eigen::Vector3d n;
  bool found = false;
  const auto takeBox = [&](int i) {
    if (!intersectBox(boxes_[i], ray, t_min, best, &t, &n)) return false;
    found = true;
    best = t;
    if (!AnyHit) *hit = Hit{t, n, boxes_[i].label, boxes_[i].albedo, boxes_[i].id};
    return true;
  };
  for (int i : large_boxes_) {
    if (takeBox(i) && AnyHit) return true;
  }
  if (gnx_ > 0) {
    // Clip the ray to the grid's bounding box (the ray may start inside it: shadow rays from a brick).
    double ta = t_min, tb = best;
    bool overlaps = true;
    for (int i = 0; i < 3 && overlaps; ++i) {
      const double o = ray.origin[i], d = ray.dir[i];
      if (std::abs(d) < 1e-15) {
        overlaps = o >= grid_min_[i] && o <= grid_max_[i];
        continue;
      }
      double t0 = (grid_min_[i] - o) / d, t1 = (grid_max_[i] - o) / d;
      if (t0 > t1) std::swap(t0, t1);
      ta = std::max(ta, t0);
      tb = std::min(tb, t1);
      overlaps = ta <= tb;
    }
    if (overlaps) {
      const Eigen::Vector3d pa = ray.origin + ta * ray.dir, pb = ray.origin + tb * ray.dir;
      const auto cellOf = [](double v, double v0, double c, int nn) {
        return std::clamp(static_cast<int>(std::floor((v - v0) / c)), 0, nn - 1);
      };
      const int i0 = cellOf(std::min(pa.x(), pb.x()), grid_min_.x(), cell_x_, gnx_);
      const int i1 = cellOf(std::max(pa.x(), pb.x()), grid_min_.x(), cell_x_, gnx_);
      const int j0 = cellOf(std::min(pa.y(), pb.y()), grid_min_.y(), cell_y_, gny_);
      const int j1 = cellOf(std::max(pa.y(), pb.y()), grid_min_.y(), cell_y_, gny_);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i)
          for (int b : cells_[static_cast<std::size_t>(j) * gnx_ + i]) {
            if (takeBox(b) && AnyHit) return true;
          }
    }
  }
  for (const Tube& tube : tubes_) {
    if (!intersectCylinder(tube.cylinder, ray, t_min, best, &t, &n)) continue;
    if (AnyHit) return true;
    found = true;
    best = t;
    *hit = Hit{t, n, kObstacle, tube.albedo, tube.id};
  }
  if (has_height_field_ &&
      intersectHeightField(height_field_, height_field_max_m_, height_field_slope_, ray, t_min, best, &t, &n)) {
    if (AnyHit) return true;
    found = true;
    best = t;
    *hit = Hit{t, n, height_field_.label, height_field_.albedo, height_field_.id};
  }
  return found;
}

template bool Scene::trace<false>(const Ray&, double, double, Hit*) const;
template bool Scene::trace<true>(const Ray&, double, double, Hit*) const;

Tube tubeOnWall(const WallTubeSpec& t, int id) {
  Tube tube;
  tube.id = id;
  tube.albedo = t.albedo;
  const double mid = 0.5 * (t.along_min_m + t.along_max_m);
  tube.cylinder.radius = t.radius_m;
  tube.cylinder.length = t.along_max_m - t.along_min_m;
  tube.cylinder.point = t.vertical ? Eigen::Vector3d(t.across_m, mid, -t.radius_m) : Eigen::Vector3d(mid, t.across_m, -t.radius_m);
  tube.cylinder.direction = t.vertical ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  return tube;
}

}  // namespace demoseg::sim
