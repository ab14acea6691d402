#include "demoseg/robot/collision.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace demoseg::robot {

double segmentSegmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                              const Eigen::Vector3d& q1) {
  // Ericson, Real-Time Collision Detection, 5.1.9 (closest points of two segments).
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double eps = 1e-18;
  double s = 0, t = 0;
  if (a <= eps && e <= eps) return r.norm();
  if (a <= eps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= eps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > eps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

namespace {
double pointBoxLocal(const Eigen::Vector3d& p, const Eigen::Vector3d& half) {
  const Eigen::Vector3d d = (p.cwiseAbs() - half).cwiseMax(0.0);
  return d.norm();
}
// Does the segment (box coordinates) cross the box? Slab clipping.
bool segmentHitsBox(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& half) {
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector3d d = p1 - p0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-15) {
      if (std::abs(p0[i]) > half[i]) return false;
      continue;
    }
    double a = (-half[i] - p0[i]) / d[i], b = (half[i] - p0[i]) / d[i];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return false;
  }
  return true;
}
}  // namespace

double pointBoxDistance(const Eigen::Vector3d& p, const Box& box) {
  return pointBoxLocal(box.pose.inverse() * p, box.half);
}

double segmentBoxDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Box& box) {
  const Pose inv = box.pose.inverse();
  const Eigen::Vector3d a = inv * p0, b = inv * p1;
  if (segmentHitsBox(a, b, box.half)) return 0.0;
  // The distance from a point to a convex set is convex, hence so is its restriction to the segment:
  // golden-section search finds the minimum (to 1e-9 of the parameter, i.e. < 1e-9 m per metre of segment).
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = 0.0, hi = 1.0;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = pointBoxLocal(a + x1 * (b - a), box.half), f2 = pointBoxLocal(a + x2 * (b - a), box.half);
  while (hi - lo > 1e-9) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = pointBoxLocal(a + x1 * (b - a), box.half);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = pointBoxLocal(a + x2 * (b - a), box.half);
    }
  }
  return std::min({f1, f2, pointBoxLocal(a, box.half), pointBoxLocal(b, box.half)});
}

double distance(const Capsule& c, const Capsule& d) {
  return segmentSegmentDistance(c.a, c.b, d.a, d.b) - c.radius - d.radius;
}
double distance(const Capsule& c, const Box& box) { return segmentBoxDistance(c.a, c.b, box) - c.radius; }
double distance(const Capsule& c, const Plane& plane) {
  return std::min(plane.signedDistance(c.a), plane.signedDistance(c.b)) - c.radius;
}

Capsule capsuleOf(const Cylinder& c) {
  const Eigen::Vector3d h = 0.5 * c.length * c.direction.normalized();
  return Capsule{c.point - h, c.point + h, c.radius};
}

const char* armBodyName(int body) {
  static const char* names[] = {"link_2", "link_3", "link_4", "tool", "bracket"};
  return body >= 0 && body < kArmBodies ? names[body] : "?";
}

namespace {
Capsule linkCapsule(const Pose& T, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) {
  return Capsule{T * a, T * b, r};
}
}  // namespace

RobotBodies robotBodies(const YoubotModel& model, const ArmFk& fk) {
  RobotBodies rb;
  using V = Eigen::Vector3d;
  // Turret: arm_link_1's cylinder (r 0.080, length 0.102, centred on the link's origin) as its box. arm_link_0
  // (r 0.093, z 0.007..0.085 above base_link) stays below the base's top plate height plus the arm's reach.
  rb.turret.pose = fk.links[1];
  rb.turret.half = Eigen::Vector3d(0.080, 0.080, 0.051);
  // arm_link_2: box 0.074 x 0.082 x 0.222 at (0, -0.032, 0.078); capsule along its long axis, radius the
  // half-diagonal of its cross-section (it encloses the box).
  rb.arm[kLink2] =
      linkCapsule(fk.links[2], V(0, -0.032, 0.078 - 0.111), V(0, -0.032, 0.078 + 0.111), std::hypot(0.037, 0.041));
  // arm_link_3: box 0.064 x 0.054 x 0.192 at (0, 0.028, 0.079).
  rb.arm[kLink3] =
      linkCapsule(fk.links[3], V(0, 0.028, 0.079 - 0.096), V(0, 0.028, 0.079 + 0.096), std::hypot(0.032, 0.027));
  // arm_link_4 (box 0.058 x 0.100 x 0.118 at (0, -0.010, 0.029)) extended over arm_link_5 and the tool
  // flange to z = 0.145.
  rb.arm[kLink4] = linkCapsule(fk.links[4], V(0, -0.010, 0.029 - 0.059), V(0, -0.010, 0.145), std::hypot(0.029, 0.050));
  // The pusher: the bracket from the flange (arm_link_5 origin), then the rod to the tip.
  const Eigen::Vector3d rod = fk.links[5] * V(model.params().tool.offset_m, 0, 0);
  rb.arm[kBracket] = Capsule{fk.links[5].translation(), rod, model.params().tool.radius_m};
  rb.arm[kTool] = Capsule{rod, fk.tip(), model.params().tool.radius_m};
  return rb;
}

RobotBodies robotBodies(const YoubotModel& model, const JointVector& q) { return robotBodies(model, model.forward(q)); }

Box baseBox() {
  Box b;
  b.pose = YoubotModel::T_base_baselink();  // centred on base_link
  b.half = 0.5 * Eigen::Vector3d(urdf::kBaseSizeX, urdf::kBaseSizeY, urdf::kBaseSizeZ);
  return b;
}

Box kinectBox(const YoubotParams& params) {
  Box b;
  b.pose = params.T_base_camera;
  b.pose.translate(Eigen::Vector3d(0, 0, -params.kinect_back_m));
  b.half = 0.5 * params.kinect_size_m;
  return b;
}

Environment Environment::transformed(const Pose& T) const {
  Environment e;
  for (const auto& c : tubes) e.tubes.push_back(Capsule{T * c.a, T * c.b, c.radius});
  for (const auto& b : boxes) e.boxes.push_back(Box{T * b.pose, b.half});
  for (const auto& p : wall_planes) e.wall_planes.push_back(p.transformed(T));
  for (const auto& b : wall_boxes) e.wall_boxes.push_back(Box{T * b.pose, b.half});
  for (const auto& p : floor_planes) e.floor_planes.push_back(p.transformed(T));
  return e;
}

CollisionChecker::CollisionChecker(const YoubotModel& model, Environment env, Clearances clearances)
    : model_(model),
      env_(std::move(env)),
      clearances_(clearances),
      base_(baseBox()),
      kinect_(kinectBox(model.params())) {}

bool CollisionChecker::isFree(const JointVector& q, double exempt) const { return run<false>(q, exempt, nullptr); }

CollisionReport CollisionChecker::check(const JointVector& q, double exempt) const {
  CollisionReport rep;
  run<true>(q, exempt, &rep);
  return rep;
}

namespace {
// Capsule-box distance, or a cheaper lower bound when that bound already clears `clearance` (bounding spheres).
template <bool Exact>
double boxDistance(const Capsule& c, const Box& b, double clearance) {
  if constexpr (!Exact) {
    const double lb =
        (0.5 * (c.a + c.b) - b.pose.translation()).norm() - 0.5 * (c.b - c.a).norm() - b.half.norm() - c.radius;
    if (lb >= clearance) return lb;
  }
  return distance(c, b);
}
}  // namespace

template <bool Report>
bool CollisionChecker::run(const JointVector& q, double exempt, CollisionReport* rep) const {
  const RobotBodies rb = robotBodies(model_, q);
  bool free = true;
  // Returns true to stop (a violation without a report).
  const auto test = [&](double d, double clearance, const char* body, const char* other, int index) {
    const double m = d - clearance;
    if constexpr (Report) {
      if (m < rep->min_distance_m) rep->min_distance_m = m;
      if (m < 0 && rep->free) {
        rep->free = false;
        rep->what = std::string(body) + " vs " + other + (index >= 0 ? " " + std::to_string(index) : "");
      }
    }
    if (m < 0) free = false;
    return !Report && m < 0;
  };
  // Tool with its contact end exempted, for the wall only.
  Capsule tool_wall = rb.arm[kTool];
  bool tool_wall_checked = true;
  if (exempt > 0) {
    const Eigen::Vector3d ab = tool_wall.b - tool_wall.a;
    const double len = ab.norm();
    if (exempt >= len) {
      tool_wall_checked = false;
    } else {
      tool_wall.b = tool_wall.a + ab * ((len - exempt) / len);
    }
  }
  for (int i = 0; i < kArmBodies; ++i) {
    const Capsule& c = rb.arm[i];
    const char* name = armBodyName(i);
    for (std::size_t k = 0; k < env_.tubes.size(); ++k) {
      if (test(distance(c, env_.tubes[k]), clearances_.obstacle_m, name, "tube", int(k))) return false;
    }
    for (std::size_t k = 0; k < env_.boxes.size(); ++k) {
      if (test(boxDistance<Report>(c, env_.boxes[k], clearances_.obstacle_m), clearances_.obstacle_m, name, "box",
               int(k)))
        return false;
    }
    for (std::size_t k = 0; k < env_.floor_planes.size(); ++k) {
      if (test(distance(c, env_.floor_planes[k]), clearances_.floor_m, name, "floor", int(k))) return false;
    }
    if (i == kTool && !tool_wall_checked) continue;
    const Capsule& cw = i == kTool ? tool_wall : c;
    for (std::size_t k = 0; k < env_.wall_planes.size(); ++k) {
      if (test(distance(cw, env_.wall_planes[k]), clearances_.wall_m, name, "wall plane", int(k))) return false;
    }
    for (std::size_t k = 0; k < env_.wall_boxes.size(); ++k) {
      if (test(boxDistance<Report>(cw, env_.wall_boxes[k], clearances_.wall_m), clearances_.wall_m, name, "wall box",
               int(k)))
        return false;
    }
  }
  // Self: the moving links against the base and the Kinect, and non-adjacent link pairs.
  for (int i : {kLink2, kLink3, kLink4, kTool, kBracket}) {
    if (test(boxDistance<Report>(rb.arm[i], base_, clearances_.self_m), clearances_.self_m, armBodyName(i), "base", -1))
      return false;
    if (test(boxDistance<Report>(rb.arm[i], kinect_, clearances_.self_m), clearances_.self_m, armBodyName(i), "kinect",
             -1))
      return false;
  }
  // Not link_2 vs link_4: the enclosing capsules of links 2 and 4 overlap by 4 cm in the candle pose already
  // (the boxes include the joint-3 housing, which the real links fold past side by side).
  for (int i : {kLink3, kLink4, kTool, kBracket}) {
    if (test(boxDistance<Report>(rb.arm[i], rb.turret, clearances_.self_m), clearances_.self_m, armBodyName(i),
             "turret", -1))
      return false;
  }
  static const int pairs[][2] = {{kLink2, kTool}, {kLink3, kTool}, {kLink2, kBracket}, {kLink3, kBracket}};
  for (const auto& p : pairs) {
    if (test(distance(rb.arm[p[0]], rb.arm[p[1]]), clearances_.self_m, armBodyName(p[0]), armBodyName(p[1]), -1)) {
      return false;
    }
  }
  return free;
}

template bool CollisionChecker::run<true>(const JointVector&, double, CollisionReport*) const;
template bool CollisionChecker::run<false>(const JointVector&, double, CollisionReport*) const;

}  // namespace demoseg::robot
