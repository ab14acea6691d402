#include "demoseg/segmentation/wall_plane.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "demoseg/core/error.hpp"

namespace demoseg {

PlaneFrame PlaneFrame::transformed(const Pose& T) const {
  PlaneFrame f;
  f.origin = T * origin;
  f.e1 = T.linear() * e1;
  f.e2 = T.linear() * e2;
  return f;
}

std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

bool WallRegion::contains(const Eigen::Vector2d& q, double margin) const {
  if (polygon.size() < 3) return false;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[(i + 1) % polygon.size()];
    const Eigen::Vector2d e = b - a;
    const double len = e.norm();
    if (len <= 0) continue;
    // Signed distance to the edge's line, positive inside for a counter-clockwise polygon.
    const double d = (e.x() * (q.y() - a.y()) - e.y() * (q.x() - a.x())) / len;
    if (d < -margin) return false;
  }
  return true;
}

double WallRegion::area() const {
  double a = 0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const auto& p = polygon[i];
    const auto& q = polygon[(i + 1) % polygon.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * std::abs(a);
}

void WallRegion::grow(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Eigen::Vector2d> all = polygon;
  // Points inside the polygon cannot change the hull: only those outside are sorted with it.
  for (const auto& p : points) {
    const Eigen::Vector2d q = frame.to2d(p);
    if (polygon.size() < 3 || !contains(q, 0.0)) all.push_back(q);
  }
  polygon = convexHull(std::move(all));
}

WallRegion WallRegion::transformed(const Pose& T) const {
  WallRegion r = *this;
  r.frame = frame.transformed(T);
  return r;
}

Plane fitPlanePca(const std::vector<Eigen::Vector3d>& pts, double* rms) {
  if (pts.size() < 3) throw DataError("fitPlanePca: fewer than 3 points");
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) C.noalias() += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  const Eigen::Vector3d n = es.eigenvectors().col(0);
  if (rms) *rms = std::sqrt(std::max(0.0, es.eigenvalues()[0]) / static_cast<double>(pts.size()));
  return Plane(n, -n.dot(mean)).orientedToward(Eigen::Vector3d::Zero());
}

namespace {
// The valid points strictly within band(z) of `plane`, as doubles: the input of every band fit here.
template <class Band>
void pointsInBand(const std::vector<Eigen::Vector3f>& points, const Plane& plane, const Band& band,
                  std::vector<Eigen::Vector3d>& in) {
  in.clear();
  for (const auto& x : points) {
    if (!ScanView::valid(x)) continue;
    const Eigen::Vector3d q = x.cast<double>();
    if (std::abs(plane.signedDistance(q)) < band(q.z())) in.push_back(q);
  }
}
}  // namespace

std::optional<Plane> refitFacePlane(const std::vector<Eigen::Vector3f>& points, const Plane& predicted,
                                    const FaceRefitParams& params, const DepthNoiseModel& noise) {
  if (!(params.search_band_m > 0 && params.min_band_m > 0 && params.max_angle_deg > 0 && params.max_offset_m > 0))
    throw ParameterError("refitFacePlane: search_band_m, min_band_m, max_angle_deg and max_offset_m must be > 0");
  Plane plane = predicted;
  std::vector<Eigen::Vector3d> in;
  // Shrinking bands: a tube standing on the face enters the first one with its flanks, which tilt the
  // first fit a little; the next, narrower bands around that fit leave only the face.
  for (const double scale : {1.0, 1.0 / 3.0, 0.0}) {
    pointsInBand(points, plane, [&](double z) {
      return scale > 0 ? scale * params.search_band_m : std::max(params.min_band_m, 3.0 * noise.sigma(z));
    }, in);
    if (in.size() < std::max<std::size_t>(params.min_points, 3)) return std::nullopt;
    Plane fit = fitPlanePca(in);
    if (fit.normal().dot(predicted.normal()) < 0) fit = Plane(-fit.normal(), -fit.d());
    plane = fit;
  }
  const double angle_deg = planeAngle(plane, predicted) * 180.0 / M_PI;
  // The offset where it matters: at the face's points, not at the sensor's origin.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : in) centre += p;
  centre /= static_cast<double>(in.size());
  if (angle_deg > params.max_angle_deg || std::abs(predicted.signedDistance(centre)) > params.max_offset_m) return std::nullopt;
  return plane;
}

namespace {

double band(const WallPlaneParams& p, const DepthNoiseModel& noise, double z) {
  return std::max(p.candidate_band_m, 3.0 * noise.sigma(z));
}

struct Ransac {
  Plane plane;
  std::vector<std::size_t> inliers;
};

Ransac ransacPlane(const std::vector<Eigen::Vector3d>& pts, const std::vector<std::size_t>& active,
                   const WallPlaneParams& p, const DepthNoiseModel& noise, std::mt19937_64& rng) {
  Ransac best;
  if (active.size() < 3) return best;
  std::uniform_int_distribution<std::size_t> pick(0, active.size() - 1);
  std::size_t best_count = 0;
  for (int it = 0; it < p.iterations; ++it) {
    const Eigen::Vector3d& a = pts[active[pick(rng)]];
    const Eigen::Vector3d& b = pts[active[pick(rng)]];
    const Eigen::Vector3d& c = pts[active[pick(rng)]];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    const Plane pl(n, -n.normalized().dot(a) * n.norm());
    std::size_t count = 0;
    for (std::size_t i : active) count += std::abs(pl.signedDistance(pts[i])) < band(p, noise, pts[i].z());
    if (count > best_count) {
      best_count = count;
      best.plane = pl;
    }
  }
  if (best_count == 0) return best;
  // Least-squares refit on the consensus set, then recollect it (removes the 3-point sample's tilt).
  for (int round = 0; round < 2; ++round) {
    best.inliers.clear();
    for (std::size_t i : active)
      if (std::abs(best.plane.signedDistance(pts[i])) < band(p, noise, pts[i].z())) best.inliers.push_back(i);
    if (best.inliers.size() < 3) break;
    std::vector<Eigen::Vector3d> in;
    in.reserve(best.inliers.size());
    for (std::size_t i : best.inliers) in.push_back(pts[i]);
    best.plane = fitPlanePca(in);
  }
  return best;
}

}  // namespace

WallPlaneResult detectWallPlane(const ScanView& view, const WallPlaneParams& p, const DepthNoiseModel& noise) {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(view.samples.size());
  for (const auto& s : view.samples) pts.push_back(s.cast<double>());
  const std::size_t need = std::max<std::size_t>(p.min_support_points,
                                                 static_cast<std::size_t>(p.min_support_fraction * pts.size()));
  if (pts.size() < need) {
    throw DataError("first frame: only " + std::to_string(pts.size()) + " valid voxel samples (" +
                    std::to_string(view.valid_count) + " valid points); a wall needs at least " +
                    std::to_string(need));
  }
  std::mt19937_64 rng(p.seed);
  std::vector<std::size_t> active(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) active[i] = i;

  WallPlaneResult result;
  std::vector<Ransac> found;
  for (int c = 0; c < p.max_candidates && active.size() >= need; ++c) {
    Ransac r = ransacPlane(pts, active, p, noise, rng);
    if (r.inliers.size() < need) break;
    PlaneCandidate cand;
    cand.plane = r.plane;
    cand.support = r.inliers.size();
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (std::size_t i : r.inliers) centroid += pts[i];
    centroid /= static_cast<double>(r.inliers.size());
    // Facing: the normal against the line of sight to the plane's inliers (not the optical axis, so a wall
    // seen off-centre is judged fairly).
    const double cosang = std::abs(r.plane.normal().dot(centroid.normalized()));
    cand.facing_angle_deg = std::acos(std::min(1.0, cosang)) * 180.0 / M_PI;
    cand.distance_m = std::abs(r.plane.d());
    cand.accepted = cand.facing_angle_deg <= p.max_facing_angle_deg;
    if (!cand.accepted) cand.reason = "does not face the camera";
    result.candidates.push_back(cand);
    found.push_back(std::move(r));
    std::vector<bool> taken(pts.size(), false);
    for (std::size_t i : found.back().inliers) taken[i] = true;
    std::vector<std::size_t> rest;
    for (std::size_t i : active)
      if (!taken[i]) rest.push_back(i);
    active.swap(rest);
  }
  // Central coverage, counted in pixels of the level image (image area, unlike voxel counts, does not
  // favour far surfaces).
  {
    const int lw = view.level_width, lh = view.level_height;
    const int u0 = static_cast<int>(lw * (0.5 - p.central_window / 2)), u1 = static_cast<int>(lw * (0.5 + p.central_window / 2));
    const int v0 = static_cast<int>(lh * (0.5 - p.central_window / 2)), v1 = static_cast<int>(lh * (0.5 + p.central_window / 2));
    std::vector<std::size_t> hits(result.candidates.size(), 0);
    std::size_t valid = 0;
    for (int v = v0; v < v1; ++v)
      for (int u = u0; u < u1; ++u) {
        const Eigen::Vector3f& x = view.level_points[static_cast<std::size_t>(v) * lw + u];
        if (!ScanView::valid(x)) continue;
        ++valid;
        const Eigen::Vector3d q = x.cast<double>();
        for (std::size_t c = 0; c < result.candidates.size(); ++c)
          hits[c] += std::abs(result.candidates[c].plane.signedDistance(q)) < band(p, noise, q.z());
      }
    for (std::size_t c = 0; c < result.candidates.size(); ++c) {
      auto& cand = result.candidates[c];
      cand.central_coverage = valid ? static_cast<double>(hits[c]) / valid : 0.0;
      if (cand.accepted && cand.central_coverage < p.min_central_coverage) {
        cand.accepted = false;
        cand.reason = "covers too little of the image centre";
      }
    }
  }
  int chosen = -1;
  for (std::size_t i = 0; i < result.candidates.size(); ++i) {
    if (!result.candidates[i].accepted) continue;
    if (chosen < 0 || result.candidates[i].central_coverage > result.candidates[chosen].central_coverage) chosen = static_cast<int>(i);
  }
  if (chosen < 0) {
    std::ostringstream s;
    s << "first frame: no dominant plane facing the camera (need >= " << need << " of " << pts.size()
      << " voxel samples, within " << p.max_facing_angle_deg << " deg of the line of sight, covering >= "
      << 100 * p.min_central_coverage << " % of the image centre); found:";
    if (result.candidates.empty()) s << " none";
    for (const auto& c : result.candidates)
      s << " [" << c.support << " samples, " << c.facing_angle_deg << " deg, " << c.distance_m << " m, "
        << 100 * c.central_coverage << " % of the centre]";
    throw DataError(s.str());
  }
  for (std::size_t i = 0; i < result.candidates.size(); ++i) {
    if (static_cast<int>(i) != chosen && result.candidates[i].accepted) result.candidates[i].reason = "covers less of the image centre than the chosen wall";
  }
  // Final fit in a band set by the sensor noise at each point, so the plane is not pulled by what stands on
  // the wall or by the wall's edges. It is fitted to the level image's points (single pixels, which is what
  // the noise band is for), not to the voxel samples: a voxel that straddles the foot of a tube holds wall
  // and tube points, and its centroid stands a few millimetres in front of the wall, inside the band. On
  // seven simulated walls the sample fit stood 0.22-0.25 mm in front of the true plane (0.01-0.045 deg off);
  // the pixel fit stands 0.002-0.023 mm off (0.007-0.011 deg). The samples still give the wall's region.
  const auto band_at = [&](double z) { return std::max(p.refine_floor_m, p.refine_k_sigma * noise.sigma(z)); };
  const auto in_band = [&](const Plane& pl, const Eigen::Vector3d& q) { return std::abs(pl.signedDistance(q)) < band_at(q.z()); };
  Plane plane = found[chosen].plane;
  std::vector<Eigen::Vector3d> px;
  px.reserve(view.level_points.size());
  for (int round = 0; round < 3; ++round) {
    pointsInBand(view.level_points, plane, band_at, px);
    if (px.size() < 3) break;
    plane = fitPlanePca(px, &result.rms_m);
  }
  std::vector<Eigen::Vector3d> in;
  for (const auto& q : pts)
    if (in_band(plane, q)) in.push_back(q);
  result.plane = plane.orientedToward(Eigen::Vector3d::Zero());
  result.inliers = in.size();
  PlaneFrame f;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& q : in) centroid += q;
  centroid /= std::max<std::size_t>(1, in.size());
  f.origin = result.plane.project(centroid);
  const Eigen::Vector3d n = result.plane.normal();
  f.e1 = (Eigen::Vector3d::UnitX() - n * n.x()).normalized();  // the camera's x projected on the wall
  f.e2 = n.cross(f.e1);
  result.region.frame = f;
  result.region.grow(in);
  return result;
}

}  // namespace demoseg
