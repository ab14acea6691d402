#include "demoseg/core/types.hpp"

#include <cmath>
#include <sstream>

#include "demoseg/core/error.hpp"

namespace demoseg {

void CameraIntrinsics::validate(const std::string& where) const {
  auto fail = [&](const std::string& why) { throw ParameterError(where + ": camera " + why); };
  if (width <= 0 || height <= 0) fail("size must be positive, got " + std::to_string(width) + "x" + std::to_string(height));
  if (!(std::isfinite(fx) && fx > 0) || !(std::isfinite(fy) && fy > 0)) fail("focal lengths fx, fy must be finite and > 0");
  if (!std::isfinite(cx) || !std::isfinite(cy)) fail("principal point cx, cy must be finite");
  if (!(std::isfinite(depth_scale) && depth_scale > 0)) {
    std::ostringstream s;
    s << "depth_scale must be finite and > 0, got " << depth_scale;
    fail(s.str());
  }
}

Plane::Plane(const Eigen::Vector4d& c) {
  // stableNorm: a plain norm() squares the components, so [1e308,0,0,0] overflowed to an infinite norm and
  // became an all-zero "unit" normal (found by fuzz.scene_json), and [1e-200,...] underflowed to zero.
  if (!c.allFinite()) throw ParameterError("Plane: coefficients must be finite");
  const double n = c.head<3>().stableNorm();
  if (!(n > 0)) throw ParameterError("Plane: the normal (a,b,c) is zero");
  coeffs = c / n;
  if (!coeffs.allFinite()) {
    throw ParameterError("Plane: d is too large for the normal's length (|d|/|n| overflows a double)");
  }
}

Plane::Plane(const Eigen::Vector3d& normal, double d) : Plane(Eigen::Vector4d(normal.x(), normal.y(), normal.z(), d)) {}

Plane Plane::transformed(const Pose& T_B_A) const {
  // n_B = R n_A; a point p_B = R p_A + t lies on the plane iff n_A.(R^T (p_B - t)) + d = 0.
  const Eigen::Vector3d n = T_B_A.linear() * normal();
  const double dd = d() - n.dot(T_B_A.translation());
  return Plane(n, dd);
}

Plane Plane::orientedToward(const Eigen::Vector3d& viewpoint) const {
  return signedDistance(viewpoint) >= 0 ? *this : Plane(Eigen::Vector4d(-coeffs));
}

double planeAngle(const Plane& a, const Plane& b) {
  const double c = std::min(1.0, std::abs(a.normal().dot(b.normal())));
  return std::acos(c);
}

Cylinder Cylinder::transformed(const Pose& T_B_A) const {
  Cylinder c = *this;
  c.point = T_B_A * point;
  c.direction = (T_B_A.linear() * direction).normalized();
  return c;
}

std::array<double, 7> poseToTum(const Pose& T) {
  Eigen::Quaterniond q(T.linear());
  q.normalize();
  const Eigen::Vector3d t = T.translation();
  return {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
}

Pose poseFromTum(const std::array<double, 7>& v, const std::string& where, double norm_tolerance) {
  for (double x : v) {
    if (!std::isfinite(x)) throw ParameterError(where + ": pose has a non-finite value");
  }
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  const double n = q.norm();
  if (std::abs(n - 1.0) > norm_tolerance) {
    std::ostringstream s;
    s << where << ": quaternion (qx qy qz qw) has norm " << n << ", not 1 (tolerance " << norm_tolerance << ")";
    throw ParameterError(s.str());
  }
  q.normalize();
  Pose T = Pose::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return T;
}

}  // namespace demoseg
