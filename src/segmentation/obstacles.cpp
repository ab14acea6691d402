#include "demoseg/segmentation/obstacles.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Dense>

namespace demoseg {
namespace {

struct ObstaclePoint {
  Eigen::Vector3d p;
  Eigen::Vector3d n;  // NaN if not estimable
  bool has_normal = false;
  int gu = 0, gv = 0;  // cell of the fitting grid
  double band = 0;     // the cylinder inlier band at this point's depth
};

double pointAxisDistance(const Eigen::Vector3d& x, const Eigen::Vector3d& p, const Eigen::Vector3d& d) {
  return (x - p).cross(d).norm();
}

// Normals from the obstacle pixels alone: a window that also took in the wall behind a thin tube would
// tilt every normal toward the wall's.
std::vector<ObstaclePoint> obstaclePoints(const ScanView& view, const LabelImage& labels, const ObstacleParams& p,
                                          std::vector<int>& grid, int& gw, int& gh) {
  const int W = view.width(), H = view.height(), s = std::max(1, p.step_px);
  gw = W / s;
  gh = H / s;
  grid.assign(static_cast<std::size_t>(gw) * gh, -1);
  std::vector<ObstaclePoint> out;
  for (int v = 0; v < gh; ++v)
    for (int u = 0; u < gw; ++u) {
      const int fu = u * s, fv = v * s;
      const std::size_t i = static_cast<std::size_t>(fv) * W + fu;
      if (labels.data[i] != kObstacle || !ScanView::valid(view.points[i])) continue;
      const Eigen::Vector3f xf = view.points[i];
      const Eigen::Vector3d x = xf.cast<double>();
      const int r = std::clamp(static_cast<int>(std::lround(p.normal_radius_m * view.camera.fx / x.z())), 1, 10);
      // Moments about x itself: small offsets keep single precision exact enough (sub-micrometre).
      const float lim2 = static_cast<float>(9.0 * p.normal_radius_m * p.normal_radius_m);
      float m[10] = {0};
      // The window is read on the fitting grid (every s-th pixel), its half-width rounded up to it: a
      // quarter of the reads for the same surface patch, and still 25 samples at 1 m.
      const int rs = (r + s - 1) / s * s;
      for (int dv = -rs; dv <= rs; dv += s) {
        const int b = fv + dv;
        if (b < 0 || b >= H) continue;
        const std::size_t row = static_cast<std::size_t>(b) * W;
        for (int du = -rs; du <= rs; du += s) {
          const int a = fu + du;
          if (a < 0 || a >= W || labels.data[row + a] != kObstacle) continue;
          const Eigen::Vector3f y = view.points[row + a] - xf;
          if (!(y.squaredNorm() <= lim2)) continue;  // also rejects NaN
          m[0] += 1;
          m[1] += y.x();
          m[2] += y.y();
          m[3] += y.z();
          m[4] += y.x() * y.x();
          m[5] += y.x() * y.y();
          m[6] += y.x() * y.z();
          m[7] += y.y() * y.y();
          m[8] += y.y() * y.z();
          m[9] += y.z() * y.z();
        }
      }
      ObstaclePoint op;
      op.p = x;
      op.gu = u;
      op.gv = v;
      if (m[0] >= 6) {
        const double n = m[0];
        const Eigen::Vector3d mean(m[1] / n, m[2] / n, m[3] / n);
        Eigen::Matrix3d C;
        C << m[4] / n, m[5] / n, m[6] / n, m[5] / n, m[7] / n, m[8] / n, m[6] / n, m[8] / n, m[9] / n;
        C -= mean * mean.transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
        es.computeDirect(C);
        Eigen::Vector3d nn = es.eigenvectors().col(0);
        if (nn.dot(x) > 0) nn = -nn;
        op.n = nn;
        op.has_normal = true;
      }
      grid[static_cast<std::size_t>(v) * gw + u] = static_cast<int>(out.size());
      out.push_back(op);
    }
  return out;
}

std::vector<std::vector<int>> clusters(const std::vector<ObstaclePoint>& pts, const std::vector<int>& grid, int gw,
                                       int gh, const ScanView& view, const ObstacleParams& p) {
  std::vector<int> comp(pts.size(), -1);
  std::vector<std::vector<int>> out;
  for (int start = 0; start < static_cast<int>(pts.size()); ++start) {
    if (comp[start] >= 0) continue;
    const int id = static_cast<int>(out.size());
    // Breadth first, the cluster's own list as the queue: members are appended in the order they are found.
    std::vector<int>& members = out.emplace_back(1, start);
    comp[start] = id;
    for (std::size_t head = 0; head < members.size(); ++head) {
      const int i = members[head];
      const int u = pts[i].gu, v = pts[i].gv;
      // Neighbours within two grid cells, joined if close in 3-D: the gap grows with the pixel footprint.
      const double footprint = pts[i].p.z() * p.step_px / view.camera.fx;
      const double gap = p.cluster_gap_m + 3.0 * footprint;
      for (int dv = -2; dv <= 2; ++dv)
        for (int du = -2; du <= 2; ++du) {
          const int a = u + du, b = v + dv;
          if (a < 0 || b < 0 || a >= gw || b >= gh) continue;
          const int j = grid[static_cast<std::size_t>(b) * gw + a];
          if (j < 0 || comp[j] >= 0) continue;
          if ((pts[j].p - pts[i].p).squaredNorm() > gap * gap) continue;
          comp[j] = id;
          members.push_back(j);
        }
    }
  }
  return out;
}

// Cylinder from two oriented points: the axis is along n1 x n2 and passes where the two normal lines meet
// in the plane perpendicular to it.
bool cylinderFrom2(const ObstaclePoint& a, const ObstaclePoint& b, Cylinder& c) {
  Eigen::Vector3d d = a.n.cross(b.n);
  if (d.norm() < 0.1) return false;  // near-parallel normals: the axis is ill-defined
  d.normalize();
  auto flat = [&](const Eigen::Vector3d& v) { return v - d * d.dot(v); };
  const Eigen::Vector3d pa = flat(a.p), pb = flat(b.p), na = flat(a.n).normalized(), nb = flat(b.n).normalized();
  // pa + s na = pb + t nb (least squares)
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = na;
  A.col(1) = -nb;
  const Eigen::Vector2d st = A.colPivHouseholderQr().solve(pb - pa);
  const Eigen::Vector3d axis_pt = 0.5 * (pa + st[0] * na + pb + st[1] * nb);
  c.point = axis_pt + d * d.dot(a.p);
  c.direction = d;
  c.radius = 0.5 * (pointAxisDistance(a.p, c.point, d) + pointAxisDistance(b.p, c.point, d));
  return std::isfinite(c.radius);
}

}  // namespace

OrientedBox boundingBox(const std::vector<Eigen::Vector3d>& pts) {
  OrientedBox box;
  if (pts.empty()) return box;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) C += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  box.axes = es.eigenvectors().rowwise().reverse();  // largest extent first
  if (box.axes.determinant() < 0) box.axes.col(2) = -box.axes.col(2);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  for (const auto& p : pts) {
    const Eigen::Vector3d q = box.axes.transpose() * (p - mean);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  box.center = mean + box.axes * (0.5 * (lo + hi));
  box.half_extents = 0.5 * (hi - lo);
  return box;
}

bool onCylinderFlank(const Cylinder& c, const Eigen::Vector3d& x) {
  const Eigen::Vector3d q = x - c.point;
  const double t = c.direction.dot(q);
  const double dist = (q - t * c.direction).norm();
  return std::abs(t) <= 0.5 * c.length + 0.01 && std::abs(dist - c.radius) < std::max(0.005, 0.5 * c.radius);
}

void fitCylinderExtent(const std::vector<Eigen::Vector3d>& pts, Cylinder& c) {
  double lo = 1e9, hi = -1e9;
  for (const auto& p : pts) {
    const double t = c.direction.dot(p - c.point);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  if (lo > hi) return;
  c.point += c.direction * (0.5 * (lo + hi));
  c.length = hi - lo;
}

Cylinder refineCylinder(const std::vector<Eigen::Vector3d>& pts, const Cylinder& init, double* rms) {
  // Parameters: axis point moved in the plane perpendicular to d (2), d tilted (2), radius (1).
  Cylinder c = init;
  c.direction.normalize();
  for (int it = 0; it < 10; ++it) {
    const Eigen::Vector3d u = c.direction.unitOrthogonal(), w = c.direction.cross(u);
    // With q = x - p split along (u, w, d), the radial unit vector is e = (a u + b w) with a = q.u / dist,
    // b = q.w / dist, so J = (-a, -b, -t a, -t b, -1) and J^T J has 14 distinct sums: accumulated as
    // scalars, a tenth of the work of a generic 5x5 rank update per point.
    double saa = 0, sab = 0, sbb = 0, staa = 0, stab = 0, stbb = 0, sttaa = 0, sttab = 0, sttbb = 0;
    double sa = 0, sb = 0, sta = 0, stb = 0, n = 0, sar = 0, sbr = 0, star = 0, stbr = 0, sr = 0;
    for (const auto& x : pts) {
      const Eigen::Vector3d q = x - c.point;
      const double t = q.dot(c.direction), qu = q.dot(u), qw = q.dot(w);
      const double dist = std::sqrt(qu * qu + qw * qw);
      if (dist < 1e-9) continue;
      const double a = qu / dist, b = qw / dist, r = dist - c.radius;
      const double aa = a * a, ab = a * b, bb = b * b;
      saa += aa; sab += ab; sbb += bb;
      staa += t * aa; stab += t * ab; stbb += t * bb;
      sttaa += t * t * aa; sttab += t * t * ab; sttbb += t * t * bb;
      sa += a; sb += b; sta += t * a; stb += t * b; n += 1;
      sar += a * r; sbr += b * r; star += t * a * r; stbr += t * b * r; sr += r;
    }
    Eigen::Matrix<double, 5, 5> H;
    H << saa, sab, staa, stab, sa,
         sab, sbb, stab, stbb, sb,
         staa, stab, sttaa, sttab, sta,
         stab, stbb, sttab, sttbb, stb,
         sa, sb, sta, stb, n;
    Eigen::Matrix<double, 5, 1> g;
    g << -sar, -sbr, -star, -stbr, -sr;
    H.diagonal().array() += 1e-12;
    const Eigen::Matrix<double, 5, 1> dx = -H.ldlt().solve(g);
    if (!dx.allFinite()) break;
    c.point += dx[0] * u + dx[1] * w;
    c.direction = (c.direction + dx[2] * u + dx[3] * w).normalized();
    c.radius += dx[4];
    if (dx.norm() < 1e-5) break;  // 10 micrometres: two orders below the sensor's noise
  }
  if (rms) {
    double s = 0;
    for (const auto& x : pts) {
      const double r = pointAxisDistance(x, c.point, c.direction) - c.radius;
      s += r * r;
    }
    *rms = pts.empty() ? 0.0 : std::sqrt(s / pts.size());
  }
  return c;
}

// A crossing tube's model (see fitObstacles): at least this many times min_cluster_points, and this many
// diameters long.
constexpr std::size_t kCrossingSupport = 2;
constexpr double kCrossingElongation = 6.0;

std::vector<Obstacle> fitObstacles(const ScanView& view, const LabelImage& labels, const ObstacleParams& p,
                                   const DepthNoiseModel& noise) {
  std::vector<int> grid;
  int gw = 0, gh = 0;
  std::vector<ObstaclePoint> pts = obstaclePoints(view, labels, p, grid, gw, gh);
  for (auto& op : pts) op.band = std::max(p.inlier_floor_m, p.inlier_k_sigma * noise.sigma(op.p.z()));
  const auto groups = clusters(pts, grid, gw, gh, view, p);
  std::mt19937_64 rng(p.seed);
  const double cos_max = std::cos(p.max_normal_angle_deg * M_PI / 180.0);
  std::vector<Obstacle> out;
  for (const auto& group : groups) {
    if (group.size() < p.min_cluster_points) continue;
    std::vector<int> remaining = group;
    const std::size_t first_of_cluster = out.size();
    for (int k = 0; k < p.max_cylinders_per_cluster && remaining.size() >= p.min_cluster_points; ++k) {
      std::vector<int> oriented;
      for (int i : remaining)
        if (pts[i].has_normal) oriented.push_back(i);
      if (oriented.size() < 2) break;
      std::uniform_int_distribution<std::size_t> pick(0, oriented.size() - 1);
      // Compared squared: this runs for every point of every sample, and a root per test was most of it.
      auto isInlier = [&](const ObstaclePoint& op, const Cylinder& c, bool check_normal) {
        const Eigen::Vector3d q = op.p - c.point;
        const Eigen::Vector3d radial = q - c.direction * c.direction.dot(q);
        const double d2 = radial.squaredNorm();
        const double lo = std::max(0.0, c.radius - op.band), hi = c.radius + op.band;
        if (d2 > hi * hi || d2 < lo * lo) return false;
        if (check_normal && op.has_normal && d2 > 0) {
          const double nr = op.n.dot(radial);
          if (nr * nr < cos_max * cos_max * d2) return false;
        }
        return true;
      };
      auto countInliers = [&](const std::vector<int>& idx, const Cylinder& c) {
        std::size_t n = 0;
        for (int i : idx) n += isInlier(pts[i], c, true);
        return n;
      };
      auto inliersOf = [&](const Cylinder& c) {
        std::vector<Eigen::Vector3d> in;
        for (int i : remaining)
          if (isInlier(pts[i], c, true)) in.push_back(pts[i].p);
        return in;
      };
      Cylinder best;
      std::size_t best_count = 0;
      // Adaptive stopping (Hartley & Zisserman, Sect. 4.7): once the best consensus says the inlier ratio is
      // w, log(1 - confidence) / log(1 - w^2) two-point samples hit an all-inlier pair with that confidence.
      // A tube's cluster is mostly tube, so this stops after tens of samples instead of the cap.
      const std::size_t min_support =
          std::max<std::size_t>(p.min_cluster_points, static_cast<std::size_t>(p.min_inlier_fraction * remaining.size()));
      // The count that finds, with the same confidence, a tube holding half the share a fit needs (the
      // support below which a sample is not even refined): a remainder with no tube in it stops there
      // instead of at the cap.
      const double half_share = 0.5 * p.min_inlier_fraction;
      const int no_tube = static_cast<int>(std::ceil(std::log(1.0 - p.ransac_confidence) / std::log(1.0 - half_share * half_share)));
      int needed = std::max(p.ransac_min_iterations, no_tube);
      // Preemptive scoring (Matas & Chum's T(d,d) idea): every sample is first scored on an evenly spaced
      // probe of at most 128 points, and counted in full only if the probe says it may beat the best (within
      // two binomial sigmas). Most samples of a tube's cluster are worse than the first good one.
      constexpr std::size_t kProbe = 128;
      std::vector<int> probe;
      const std::size_t probe_step = std::max<std::size_t>(1, remaining.size() / kProbe);
      for (std::size_t i = 0; i < remaining.size(); i += probe_step) probe.push_back(remaining[i]);
      std::size_t best_probe = 0;
      for (int it = 0; it < std::min(needed, p.ransac_iterations); ++it) {
        const ObstaclePoint& a = pts[oriented[pick(rng)]];
        const ObstaclePoint& b = pts[oriented[pick(rng)]];
        Cylinder c;
        if (!cylinderFrom2(a, b, c) || c.radius < p.min_radius_m || c.radius > p.max_radius_m) continue;
        const std::size_t probe_count = countInliers(probe, c);
        if (static_cast<double>(probe_count) < static_cast<double>(best_probe) - 2.0 * std::sqrt(static_cast<double>(best_probe))) continue;
        best_probe = std::max(best_probe, probe_count);
        std::size_t count = countInliers(remaining, c);
        if (count > best_count && count >= p.min_cluster_points && count < min_support) {
          // Local optimisation (Chum et al., LO-RANSAC): a two-point sample's radius and axis carry the noise of
          // two normals, so on stereo-grade data its band can hold well under the true inlier share. Refining
          // each new best on its consensus set before scoring it makes the acceptance test and the adaptive
          // count judge the model the data support, not a lucky or unlucky pair. A sample that already has the
          // support needed is left to the final refinement: on Kinect-grade tubes that is nearly every one.
          // The refined model's inlier set is both its score and the next round's input: one pass each.
          std::vector<Eigen::Vector3d> lo = inliersOf(c);
          for (int round = 0; round < 3; ++round) {
            const Cylinder refined = refineCylinder(lo, c);
            if (!(refined.radius >= p.min_radius_m && refined.radius <= p.max_radius_m) || !refined.direction.allFinite()) break;
            std::vector<Eigen::Vector3d> next = inliersOf(refined);
            if (next.size() <= count) break;
            c = refined;
            count = next.size();
            lo.swap(next);
          }
        }
        if (count > best_count) {
          best_count = count;
          best = c;
          const double w = static_cast<double>(count) / static_cast<double>(remaining.size());
          const double miss = 1.0 - std::min(w * w, 1.0 - 1e-12);
          const double n = std::ceil(std::log(1.0 - p.ransac_confidence) / std::log(miss));
          // A weak best asks for more samples than a model worth keeping ever needs: no_tube bounds it.
          needed = std::max(p.ransac_min_iterations, std::min(no_tube, static_cast<int>(std::min(n, 1e6))));
        }
      }
      // Far from a tube even by the crossing rule below: skip the refinement (and the model, below).
      const std::size_t min_crossing = std::min(min_support / 2, kCrossingSupport * p.min_cluster_points);
      if (best_count < min_crossing) break;
      // Least squares on the consensus set, twice with re-collection (the sample's radius is noisy).
      std::vector<Eigen::Vector3d> in;
      std::vector<int> in_idx;
      Cylinder c = best;
      double rms = 0;
      for (int round = 0; round < 3; ++round) {
        in.clear();
        in_idx.clear();
        for (int i : remaining)
          if (isInlier(pts[i], c, round == 0)) {
            in.push_back(pts[i].p);
            in_idx.push_back(i);
          }
        if (in.size() < 6) break;
        c = refineCylinder(in, c, &rms);
      }
      // Judged on the refined model's support, the set that is reported: noisy normals (stereo, grazing
      // views) cut the normal-checked consensus of even the right model well below the surface's share.
      if (in.size() < min_crossing || c.radius < p.min_radius_m || c.radius > p.max_radius_m) break;
      fitCylinderExtent(in, c);
      // Tubes that cross (a run and the drops over it) touch in the image and make one cluster, in which no
      // tube holds the share a lone tube's cluster gives: the 1.0 x 0.6 m wall's seed 16 fitted none of its
      // three, and the arm kept off a cloud of unexplained voxels, padded wider than the tubes, instead. A
      // model short of the share stands if it is a tube by shape: half the share, enough points, and its
      // support as long as kCrossingElongation diameters. A flat face gives a cylinder of that radius only a
      // strip (its normals are not radial), well under half of the face's points.
      const bool tube_by_share = in.size() >= min_support;
      const bool tube_by_shape = in.size() >= min_support / 2 && in.size() >= kCrossingSupport * p.min_cluster_points &&
                                 c.length >= kCrossingElongation * 2.0 * c.radius;
      if (!tube_by_share && !tube_by_shape) break;
      Obstacle o;
      o.type = Obstacle::Type::Cylinder;
      o.cylinder = c;
      o.box = boundingBox(in);
      o.points = in.size();
      o.rms_m = rms;
      out.push_back(o);
      std::vector<bool> used(pts.size(), false);
      for (int i : in_idx) used[i] = true;
      std::vector<int> rest;
      for (int i : remaining)
        if (!used[i]) rest.push_back(i);
      remaining.swap(rest);
    }
    // Points on a fitted tube's flanks that missed its inlier band (grazing noise) are that tube, not a
    // separate obstacle: absorb them before deciding whether a generic remainder is left.
    std::vector<Eigen::Vector3d> rest;
    for (int i : remaining) {
      bool absorbed = false;
      for (std::size_t k = first_of_cluster; k < out.size() && !absorbed; ++k)
        absorbed = onCylinderFlank(out[k].cylinder, pts[i].p);
      if (!absorbed) rest.push_back(pts[i].p);
    }
    if (rest.size() >= p.min_cluster_points) {
      Obstacle o;
      o.type = Obstacle::Type::Box;
      o.box = boundingBox(rest);
      o.points = rest.size();
      out.push_back(o);
    }
  }
  return out;
}

}  // namespace demoseg
