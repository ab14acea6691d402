#include "demoseg/eval/metrics.hpp"

#include <cmath>

namespace demoseg::eval {

PlaneDisplacement planeDisplacement(const Plane& est, const Plane& truth, const Eigen::Vector3d& centre) {
  PlaneDisplacement d;
  d.angle_deg = planeAngle(est, truth) * 180.0 / M_PI;
  d.offset_m = std::abs(est.signedDistance(truth.project(centre)));
  return d;
}

SegmentationIndex segmentationIndex(const LabelImage& est, const LabelImage& truth) {
  SegmentationIndex s;
  const std::size_t n = std::min(est.data.size(), truth.data.size());
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t t = truth.data[i];
    if (t != kWall && t != kObstacle) continue;
    ++s.evaluated;
    s.wrong += est.data[i] != t;
  }
  return s;
}

PoseError poseError(const Pose& est, const Pose& truth) {
  const Pose e = est.inverse() * truth;
  return {e.translation().norm(), Eigen::AngleAxisd(e.linear()).angle() * 180.0 / M_PI};
}

std::optional<Eigen::Vector3d> wallCentre(const ScanView& view, const LabelImage& truth, const Plane& plane) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (std::size_t i = 0; i < view.points.size() && i < truth.data.size(); ++i) {
    if (truth.data[i] != kWall || !ScanView::valid(view.points[i])) continue;
    sum += view.points[i].cast<double>();
    ++n;
  }
  if (!n) return std::nullopt;
  return plane.project(sum / static_cast<double>(n));
}

bool cylinderMatches(const Cylinder& fit, const Cylinder& truth, const ObstacleCheckParams& p) {
  const double ang = std::acos(std::min(1.0, std::abs(fit.direction.dot(truth.direction)))) * 180.0 / M_PI;
  const Eigen::Vector3d q = fit.point - truth.point;
  const double axis = (q - truth.direction * truth.direction.dot(q)).norm();
  return ang <= p.angle_tolerance_deg && axis <= p.axis_tolerance_m && std::abs(fit.radius - truth.radius) <= p.radius_tolerance_m;
}

namespace {
// Distance from x to the surface of a finite cylinder's lateral face (infinite beyond the caps + band).
double surfaceDistance(const Eigen::Vector3d& x, const Cylinder& c, double band) {
  const Eigen::Vector3d q = x - c.point;
  const double t = c.direction.dot(q);
  if (std::abs(t) > 0.5 * c.length + band) return 1e9;
  return std::abs((q - t * c.direction).norm() - c.radius);
}
}  // namespace

ObstacleCheck checkObstacles(const std::vector<Obstacle>& est, const std::vector<Cylinder>& truth, const ScanView& view,
                             const LabelImage& labels, const ObstacleCheckParams& p) {
  ObstacleCheck out;
  out.visible_points.assign(truth.size(), 0);
  for (std::size_t i = 0; i < view.points.size() && i < labels.data.size(); ++i) {
    if (labels.data[i] != kObstacle || !ScanView::valid(view.points[i])) continue;
    const Eigen::Vector3d x = view.points[i].cast<double>();
    int best = -1;
    double best_d = p.surface_band_m;
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const double d = surfaceDistance(x, truth[k], p.surface_band_m);
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(k);
      }
    }
    if (best >= 0) ++out.visible_points[best];
  }
  for (std::size_t k = 0; k < truth.size(); ++k) {
    if (out.visible_points[k] < p.min_visible_points) continue;
    bool found = false;
    for (const auto& o : est) found = found || (o.type == Obstacle::Type::Cylinder && cylinderMatches(o.cylinder, truth[k], p));
    out.missed += !found;
  }
  for (const auto& o : est) {
    bool matches = false;
    for (const auto& t : truth) {
      if (o.type == Obstacle::Type::Cylinder) {
        matches = matches || cylinderMatches(o.cylinder, t, p);
      } else {
        // A generic box matches a tube it sits on: its centre within the tube's surface band.
        matches = matches || surfaceDistance(o.box.center, t, 0.02) < t.radius + 0.02;
      }
    }
    out.spurious += !matches;
  }
  return out;
}

}  // namespace demoseg::eval
