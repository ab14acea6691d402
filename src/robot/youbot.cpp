#include "demoseg/robot/youbot.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "demoseg/core/error.hpp"

namespace demoseg::robot {

using urdf::deg;
using urdf::kPi;

bool JointLimits::contains(const JointVector& q, double tol) const {
  for (int i = 0; i < kArmJoints; ++i) {
    if (!(q[i] >= lower[i] - tol && q[i] <= upper[i] + tol)) return false;
  }
  return true;
}

JointLimits urdfJointLimits() {
  JointLimits l;
  // limits.urdf.xacro: joint_i_limit = pi * (a + b) / 180; joint 3 is [-limit, 0], the others [0, limit].
  l.lower << 0.0, 0.0, -kPi * (146.0 + 151.0) / 180.0, 0.0, 0.0;
  l.upper << kPi * (169.0 + 169.0) / 180.0, kPi * (90.0 + 65.0) / 180.0, 0.0, kPi * (102.5 + 102.5) / 180.0,
      kPi * (167.5 + 167.5) / 180.0;
  return l;
}

Pose kinectExtrinsic(double height_m, double forward_m, double target_height_m, double standoff_m) {
  if (!(standoff_m > 0)) throw ParameterError("robot::kinectExtrinsic: standoff_m must be > 0");
  // The same construction as sim::kinectMount(): pitching down is a rotation of -pitch about camera x.
  const double pitch = std::atan2(height_m - target_height_m, standoff_m);
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.0, -height_m, forward_m);
  return T;
}

Pose kinectTiltMotion(double tilt_rad, double pivot_below_m) {
  // About the camera's x axis: +tilt turns the optical axis (z) toward -y, up.
  const Eigen::Vector3d pivot(0.0, pivot_below_m, 0.0);
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T.translation() = pivot - T.linear() * pivot;
  return T;
}

void YoubotParams::validate() const {
  const auto fail = [](const std::string& why) { throw ParameterError("robot::YoubotParams: " + why); };
  if (!(tool.length_m >= 0 && tool.length_m < 1.0)) fail("tool.length_m must be in [0, 1) m");
  if (!(tool.radius_m > 0 && tool.radius_m < 0.1)) fail("tool.radius_m must be in (0, 0.1) m");
  if (!(tool.offset_m >= 0 && tool.offset_m < 0.5)) fail("tool.offset_m must be in [0, 0.5) m");
  for (int i = 0; i < kArmJoints; ++i) {
    if (!(limits.lower[i] <= limits.upper[i])) fail("joint limits: lower > upper for joint " + std::to_string(i + 1));
  }
  if (!(kinect_size_m.minCoeff() > 0)) fail("kinect_size_m must be > 0");
  if (!(kinect_tilt_pivot_m >= 0 && kinect_tilt_pivot_m < 0.2)) fail("kinect_tilt_pivot_m must be in [0, 0.2) m");
}

JointVector candlePose() {
  JointVector q;
  q << urdf::kJ1Yaw, -urdf::kJ2Pitch, -urdf::kJ3Pitch, -urdf::kJ4Pitch, urdf::kJ5Yaw;
  return q;
}

void interpolateJoints(const JointVector& a, const JointVector& b, double step, std::vector<JointVector>& out) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
  for (int i = 1; i < n; ++i) out.push_back(a + (b - a) * (double(i) / n));
  out.push_back(b);  // exactly: a + (b - a) need not round to b, and a streamed arm must arrive at park
}

JointVector parkPose() {
  // Planar angles: heading 70 deg (to the left), alpha2 30 deg, alpha3 -15 deg, alpha4 0 (tool up), roll 0.
  JointVector q;
  q << deg(100), deg(95), deg(-191), deg(117.5), deg(167.5);
  return q;
}

JointVector planarAngles(const JointVector& q) {
  JointVector a;
  a[0] = urdf::kJ1Yaw - q[0];
  a[1] = q[1] + urdf::kJ2Pitch;
  a[2] = a[1] + q[2] + urdf::kJ3Pitch;
  a[3] = a[2] + q[3] + urdf::kJ4Pitch;
  a[4] = urdf::kJ5Yaw - q[4];
  return a;
}

namespace {

Pose urdfJoint(double x, double z, double pitch, double yaw, const Eigen::Vector3d& axis, double q) {
  // URDF: T = Trans(xyz) * Rz(yaw) Ry(pitch) Rx(roll) * Rot(axis, q); roll is 0 for every arm joint.
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(x, 0.0, z);
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(q, axis))
                   .toRotationMatrix();
  return T;
}

// The value v + 2 pi k inside [lo, hi] (with tolerance), if any; limits span less than 2 pi.
bool wrapInto(double v, double lo, double hi, double* out) {
  constexpr double tol = 1e-9;
  for (int k = -2; k <= 2; ++k) {
    const double w = v + 2.0 * kPi * k;
    if (w >= lo - tol && w <= hi + tol) {
      *out = std::min(std::max(w, lo), hi);
      return true;
    }
  }
  return false;
}

constexpr double kShoulderR = urdf::kJ2X;                              // radial offset of joint 2
constexpr double kShoulderH = urdf::kArm0Z + urdf::kJ1Z + urdf::kJ2Z;  // joint 2 above base_link

}  // namespace

YoubotModel::YoubotModel(const YoubotParams& params) : params_(params) { params_.validate(); }

Pose YoubotModel::T_base_baselink() {
  Pose T = Pose::Identity();
  // base_link x (forward) = base +z, y (left) = base -x, z (up) = base -y.
  T.linear() << 0, -1, 0,  //
      0, 0, -1,            //
      1, 0, 0;
  T.translation() = Eigen::Vector3d(0.0, -urdf::kBaseLinkHeight, 0.0);
  return T;
}

double YoubotModel::joint1Forward() { return urdf::kArm0X + urdf::kJ1X; }

ArmFk YoubotModel::forward(const JointVector& q) const {
  ArmFk fk;
  Pose T = T_base_baselink();
  Pose j0 = Pose::Identity();
  j0.translation() = Eigen::Vector3d(urdf::kArm0X, 0.0, urdf::kArm0Z);
  T = T * j0;
  fk.links[0] = T;
  T = T * urdfJoint(urdf::kJ1X, urdf::kJ1Z, 0.0, urdf::kJ1Yaw, -Eigen::Vector3d::UnitZ(), q[0]);
  fk.links[1] = T;
  T = T * urdfJoint(urdf::kJ2X, urdf::kJ2Z, urdf::kJ2Pitch, 0.0, Eigen::Vector3d::UnitY(), q[1]);
  fk.links[2] = T;
  T = T * urdfJoint(0.0, urdf::kJ3Z, urdf::kJ3Pitch, 0.0, Eigen::Vector3d::UnitY(), q[2]);
  fk.links[3] = T;
  T = T * urdfJoint(0.0, urdf::kJ4Z, urdf::kJ4Pitch, 0.0, Eigen::Vector3d::UnitY(), q[3]);
  fk.links[4] = T;
  T = T * urdfJoint(urdf::kJ5X, urdf::kJ5Z, 0.0, urdf::kJ5Yaw, -Eigen::Vector3d::UnitZ(), q[4]);
  fk.links[5] = T;
  Pose tip = Pose::Identity();
  tip.translation() = Eigen::Vector3d(params_.tool.offset_m, 0.0, params_.tool.length_m);
  fk.tool = T * tip;
  return fk;
}

namespace {
// `desired` projected onto the vertical plane with horizontal normal `n` (unit; zero when `desired` is
// along n), and the angle it turned by.
Eigen::Vector3d ontoPlane(const Eigen::Vector3d& desired, const Eigen::Vector3d& n, double* deviation_rad) {
  Eigen::Vector3d p = desired - desired.dot(n) * n;
  const double len = p.norm();
  if (len < 1e-12) {
    if (deviation_rad) *deviation_rad = kPi / 2;
    return Eigen::Vector3d::Zero();
  }
  p /= len;
  if (deviation_rad) *deviation_rad = std::acos(std::min(1.0, std::max(-1.0, p.dot(desired.normalized()))));
  return p;
}
}  // namespace

Eigen::Vector3d YoubotModel::projectApproach(const Eigen::Vector3d& tip, const Eigen::Vector3d& desired,
                                             double* deviation_rad) {
  // Arm plane: vertical (contains base y) and through joint 1's axis (x = 0, z = joint1Forward()) and the tip.
  Eigen::Vector2d radial(tip.x(), tip.z() - joint1Forward());  // (x, z) components
  Eigen::Vector3d n;                                           // plane normal, horizontal
  if (radial.norm() < 1e-9) {
    // Tip on the axis: any vertical plane contains it; take the one containing `desired`.
    if (deviation_rad) *deviation_rad = 0.0;
    return desired.normalized();
  }
  radial.normalize();
  n = Eigen::Vector3d(-radial.y(), 0.0, radial.x());
  return ontoPlane(desired, n, deviation_rad);
}

Eigen::Vector3d YoubotModel::projectApproach(const Eigen::Vector3d& tip, const Eigen::Vector3d& desired, double roll,
                                             double* deviation_rad) const {
  const double side = params_.tool.offset_m * std::sin(roll);
  const Eigen::Vector2d radial(tip.x(), tip.z() - joint1Forward());  // (x, z) components
  const double r0 = radial.norm();
  if (std::abs(side) < 1e-12 || r0 <= std::abs(side)) return projectApproach(tip, desired, deviation_rad);
  // inverse()'s forward branch in the base frame (x right, z forward; base_link's y is -x): its plane's
  // heading is the tip's bearing turned by atan2(side, r) about the vertical axis, toward base_link's +y.
  const double theta = std::atan2(-radial.x(), radial.y());
  const double psi = theta - std::atan2(side, std::sqrt(r0 * r0 - side * side));
  const Eigen::Vector3d n(std::cos(psi), 0.0, std::sin(psi));  // horizontal, across the plane (x = -sin, z = cos along)
  return ontoPlane(desired, n, deviation_rad);
}

IkResult YoubotModel::inverse(const Eigen::Vector3d& tip, const Eigen::Vector3d& approach, double roll) const {
  IkResult res;
  const Pose T_bl_base = T_base_baselink().inverse();
  const Eigen::Vector3d p = T_bl_base * tip;
  Eigen::Vector3d a = T_bl_base.linear() * approach.normalized();
  // Radial direction from joint 1's axis (base_link: x = joint1Forward(), y = 0).
  const Eigen::Vector2d d(p.x() - joint1Forward(), p.y());
  const double L = params_.tool.length_m, C = params_.tool.offset_m;
  // The bracket along arm_link_5's x, which joint 5 turns by the roll about the approach: x5 = cos(roll) x4 +
  // sin(roll) y4, and y4 is the arm plane's normal n (left of the radial). Its in-plane part adds to joint 5's
  // offset along x4; its normal part `side` moves the tip off the arm's plane, which then passes beside the tip:
  // the tip = joint 1's axis + r e(psi) + side n(psi).
  const double X = urdf::kJ5X + C * std::cos(roll), side = C * std::sin(roll);
  const double r0 = d.norm(), h = p.z(), a_h = a.z();
  double theta;
  if (r0 > 1e-9) {
    theta = std::atan2(d.y(), d.x());
  } else if (std::hypot(a.x(), a.y()) > 1e-9) {
    theta = std::atan2(a.y(), a.x());
  } else {
    theta = 0.0;
  }
  if (r0 < std::abs(side)) {  // the tip is nearer joint 1's axis than the bracket reaches across
    res.out_of_reach = 4;
    return res;
  }
  const double rp = std::sqrt(r0 * r0 - side * side);
  const double l2 = urdf::kJ3Z, l3 = urdf::kJ4Z;
  int planes = 0;
  for (int branch = 0; branch < 2; ++branch) {
    const double sgn = branch == 0 ? 1.0 : -1.0;
    // Backward: the same construction with the radial negative (heading psi + 180 deg for a straight tool).
    const double r = sgn * rp;
    const double psi = theta - std::atan2(side, r);
    const double cp = std::cos(psi), sp = std::sin(psi);
    if (std::abs(-sp * a.x() + cp * a.y()) > 1e-6) continue;  // the approach crosses this branch's plane
    ++planes;
    const double a_r = cp * a.x() + sp * a.y();
    const double alpha4 = std::atan2(a_r, a_h);
    const double s4 = std::sin(alpha4), c4 = std::cos(alpha4);
    // Tip = P4 + (kJ5Z + L) u(alpha4) + (kJ5X + C) x4(alpha4), u = (sin, cos), x4 = (cos, -sin) in (r, h).
    const double p4r = r - (urdf::kJ5Z + L) * s4 - X * c4;
    const double p4h = h - (urdf::kJ5Z + L) * c4 + X * s4;
    const double wr = p4r - kShoulderR, wh = p4h - kShoulderH;
    const double D2 = wr * wr + wh * wh;
    const double cb = (D2 - l2 * l2 - l3 * l3) / (2.0 * l2 * l3);
    if (cb > 1.0 + 1e-12 || cb < -1.0 - 1e-12) {
      ++res.out_of_reach;
      ++res.out_of_reach;  // both elbows of this branch
      continue;
    }
    const double beta_abs = std::acos(std::min(1.0, std::max(-1.0, cb)));
    const double gamma = std::atan2(wr, wh);
    for (int elbow = 0; elbow < 2; ++elbow) {
      const double beta = elbow == 0 ? beta_abs : -beta_abs;
      if (elbow == 1 && beta_abs == 0.0) break;  // straight arm: one solution
      const double alpha2 = gamma - std::atan2(l3 * std::sin(beta), l2 + l3 * std::cos(beta));
      const double alpha3 = alpha2 + beta;
      JointVector q;
      bool ok = wrapInto(urdf::kJ1Yaw - psi, params_.limits.lower[0], params_.limits.upper[0], &q[0]);
      ok = wrapInto(alpha2 - urdf::kJ2Pitch, params_.limits.lower[1], params_.limits.upper[1], &q[1]) && ok;
      ok = wrapInto(beta - urdf::kJ3Pitch, params_.limits.lower[2], params_.limits.upper[2], &q[2]) && ok;
      ok = wrapInto(alpha4 - alpha3 - urdf::kJ4Pitch, params_.limits.lower[3], params_.limits.upper[3], &q[3]) && ok;
      ok = wrapInto(urdf::kJ5Yaw - roll, params_.limits.lower[4], params_.limits.upper[4], &q[4]) && ok;
      if (!ok) {
        ++res.out_of_limits;
        continue;
      }
      IkSolution s;
      s.q = q;
      s.forward = branch == 0;
      // Elbow above the shoulder-wrist line: the elbow's height against the line's height at its radial
      // coordinate, by the sign of the 2-D cross product (w x e) taken with the up direction.
      const double er = l2 * std::sin(alpha2), eh = l2 * std::cos(alpha2);
      const double cross = wr * eh - wh * er;  // > 0: elbow to the left of w in (r, h), i.e. above for wr > 0
      s.elbow_up = (wr >= 0 ? cross > 0 : cross < 0);
      if (std::abs(wr) < 1e-12) s.elbow_up = er * wh < 0;  // vertical w: "up" = toward the arm's forward side
      res.solutions.push_back(s);
    }
  }
  if (planes == 0) res.in_plane = false;
  return res;
}

}  // namespace demoseg::robot
