#include "demoseg/segmentation/feedback.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

namespace demoseg {

double axisDistance(const Cylinder& a, const Cylinder& b) {
  const Eigen::Vector3d q = a.point - b.point;
  return (q - b.direction * b.direction.dot(q)).norm();
}

bool sameCylinder(const Cylinder& a, const Cylinder& b, const FeedbackParams& p) {
  const double ang = std::acos(std::min(1.0, std::abs(a.direction.dot(b.direction)))) * 180.0 / M_PI;
  return ang <= p.match_angle_deg && axisDistance(a, b) <= p.match_axis_m &&
         std::abs(a.radius - b.radius) <= p.match_radius_m;
}

namespace {

std::optional<Plane> contactPlane(const std::vector<Cylinder>& cyl, const Plane& wall, double min_spread_m) {
  std::vector<Eigen::Vector3d> pts;
  for (const auto& c : cyl) {
    Eigen::Vector3d toward = wall.normal() - c.direction * c.direction.dot(wall.normal());
    if (toward.norm() < 0.5) continue;  // axis nearly along the wall normal: no contact line
    toward.normalize();
    const Eigen::Vector3d contact = c.point - c.radius * toward;
    // Sample the line over its observed extent so long tubes weigh more than stubs.
    const int n = 5;
    for (int i = 0; i < n; ++i) {
      const double t = (static_cast<double>(i) / (n - 1) - 0.5) * c.length;
      pts.push_back(contact + t * c.direction);
    }
  }
  if (pts.size() < 10) return std::nullopt;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) C += (p - mean) * (p - mean).transpose();
  C /= static_cast<double>(pts.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  // Collinear contact lines (parallel tubes side by side along one line) leave the plane free to spin.
  if (std::sqrt(std::max(0.0, es.eigenvalues()[1])) < min_spread_m / 2) return std::nullopt;
  const Eigen::Vector3d n = es.eigenvectors().col(0);
  Plane p(n, -n.dot(mean));
  if (p.normal().dot(wall.normal()) < 0) p = Plane(Eigen::Vector4d(-p.coeffs));
  return p;
}

}  // namespace

std::optional<Plane> planeFromContactLines(const std::vector<Cylinder>& cyl, const Plane& wall, double min_spread_m) {
  if (cyl.size() < 2) return std::nullopt;
  // Where a tube touches the wall depends on the wall's normal, which is what we estimate: start from the
  // propagated plane and re-derive the contact lines from each new estimate (converges in a few steps; the
  // error is second order in the tilt).
  std::optional<Plane> p = contactPlane(cyl, wall, min_spread_m);
  for (int it = 0; it < 4 && p; ++it) {
    const auto next = contactPlane(cyl, *p, min_spread_m);
    if (!next) break;
    p = next;
  }
  return p;
}

}  // namespace demoseg
