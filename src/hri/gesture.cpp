#include "demoseg/hri/gesture.hpp"

#include <cmath>
#include <sstream>

#include "demoseg/core/error.hpp"

namespace demoseg::hri {

const char* toString(PrimitiveKind k) { return k == PrimitiveKind::WalledInTube ? "walled_in_tube" : "no_go_region"; }

const char* toString(SequenceStatus s) {
  switch (s) {
    case SequenceStatus::Tube: return "tube";
    case SequenceStatus::NoGo: return "no_go";
    case SequenceStatus::SingleWaypoint: return "single_waypoint";
    case SequenceStatus::DegeneratePolygon: return "degenerate_polygon";
    case SequenceStatus::NotPlanar: return "not_planar";
    case SequenceStatus::OutsideWall: return "outside_wall";
  }
  return "?";
}

void GestureParams::validate() const {
  auto bad = [](const std::string& what) { throw ParameterError("hri::GestureParams: " + what); };
  if (!(sequence_gap_s > 0)) bad("sequence_gap_s must be > 0");
  if (!(close_radius_m > 0)) bad("close_radius_m must be > 0");
  if (!(tube_radius_m > 0)) bad("tube_radius_m must be > 0");
  if (!(tube_depth_m >= 0)) bad("tube_depth_m must be >= 0");
  if (!(min_edge_m >= 0)) bad("min_edge_m must be >= 0");
  if (!(wall_sample_m > 0)) bad("wall_sample_m must be > 0");
}

std::vector<robot::Capsule> DesignatedPrimitive::capsules() const {
  std::vector<robot::Capsule> out;
  if (kind != PrimitiveKind::WalledInTube) return out;
  for (std::size_t i = 1; i < points.size(); ++i) out.push_back({points[i - 1], points[i], radius_m});
  return out;
}

bool DesignatedPrimitive::containsOnWall(const Eigen::Vector3d& p) const {
  if (kind != PrimitiveKind::NoGoRegion || points.size() < 3) return false;
  // 2D even-odd test in a basis of the plane.
  const Eigen::Vector3d n = plane.normal();
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  const Eigen::Vector3d q = plane.project(p);
  bool inside = false;
  for (std::size_t i = 0, j = points.size() - 1; i < points.size(); j = i++) {
    const double xi = points[i].dot(e1), yi = points[i].dot(e2), xj = points[j].dot(e1), yj = points[j].dot(e2);
    const double x = q.dot(e1), y = q.dot(e2);
    if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) inside = !inside;
  }
  return inside;
}

GestureGrammar::GestureGrammar(const GestureParams& params) : params_(params) { params_.validate(); }

std::optional<SequenceResult> GestureGrammar::addWaypoint(const Waypoint& w, const WallSupport& wall) {
  last_seen_s_ = w.time_s;
  if (!pending_.empty() && pending_.size() >= 2 &&
      (w.point - pending_.front().point).norm() <= params_.close_radius_m) {
    pending_.push_back(w);
    return conclude(true, w.time_s, wall);
  }
  if (pending_.size() == 1 && (w.point - pending_.front().point).norm() <= params_.close_radius_m) {
    // Back at the first way-point after only one other: a closed figure needs 3 corners.
    pending_.push_back(w);
    return conclude(true, w.time_s, wall);
  }
  pending_.push_back(w);
  return std::nullopt;
}

std::optional<SequenceResult> GestureGrammar::tick(double t, bool seen, const WallSupport& wall) {
  if (seen) last_seen_s_ = t;
  if (pending_.empty() || t - last_seen_s_ < params_.sequence_gap_s) return std::nullopt;
  return conclude(false, t, wall);
}

std::optional<SequenceResult> GestureGrammar::finish(double t, const WallSupport& wall) {
  if (pending_.empty()) return std::nullopt;
  return conclude(false, t, wall);
}

SequenceResult GestureGrammar::conclude(bool closed, double t, const WallSupport& wall) {
  SequenceResult r;
  r.waypoints.swap(pending_);
  r.time_s = t;
  std::ostringstream msg;
  // Corners: the way-points, with repeats (closer than min_edge_m to the previous) merged.
  std::vector<Eigen::Vector3d> corners;
  std::vector<int> ids;
  const std::size_t n_use = closed ? r.waypoints.size() - 1 : r.waypoints.size();
  for (std::size_t i = 0; i < n_use; ++i) {
    const auto& p = r.waypoints[i].point;
    if (!corners.empty() && (p - corners.back()).norm() < params_.min_edge_m) continue;
    corners.push_back(p);
    ids.push_back(r.waypoints[i].index);
  }
  if (!closed && r.waypoints.size() == 1) {
    r.status = SequenceStatus::SingleWaypoint;
    r.message = "a sequence of one way-point is neither a tube nor a region: no primitive";
    return r;
  }
  if (closed && corners.size() < 3) {
    r.status = SequenceStatus::DegeneratePolygon;
    msg << "the sequence returned to its first way-point after " << corners.size()
        << " distinct corner(s); a no-go region needs 3: no primitive";
    r.message = msg.str();
    return r;
  }
  if (!closed && corners.size() < 2) {
    r.status = SequenceStatus::SingleWaypoint;
    r.message = "all way-points of the sequence are at one place: no primitive";
    return r;
  }
  std::vector<Eigen::Vector3d> all;
  for (const auto& w : r.waypoints) all.push_back(w.point);
  const auto plane = wall.planeThrough(all);
  if (!plane) {
    r.status = SequenceStatus::NotPlanar;
    r.message = "the way-points do not lie on one wall plane (some are off the wall): no primitive";
    return r;
  }
  std::vector<Eigen::Vector3d> on_wall;
  for (const auto& c : corners) on_wall.push_back(plane->project(c));
  // Check the on-wall footprint: every corner and samples along every edge (closing edge for a polygon).
  const std::size_t edges = closed ? on_wall.size() : on_wall.size() - 1;
  int off = 0, unknown = 0, total = 0;
  for (std::size_t e = 0; e < edges; ++e) {
    const Eigen::Vector3d& a = on_wall[e];
    const Eigen::Vector3d& b = on_wall[(e + 1) % on_wall.size()];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / params_.wall_sample_m)));
    for (int s = 0; s <= steps; ++s) {
      const WallCheck c = wall.check(a + (b - a) * (static_cast<double>(s) / steps), *plane);
      ++total;
      off += c == WallCheck::Off;
      unknown += c == WallCheck::Unknown;
    }
  }
  if (off > 0) {
    r.status = SequenceStatus::OutsideWall;
    msg << (closed ? "the no-go region" : "the tube") << " leaves the wall (" << off << " of " << total
        << " points along it are not on the wall: a hole or beyond its edge): no primitive";
    r.message = msg.str();
    return r;
  }
  DesignatedPrimitive prim;
  prim.plane = *plane;
  prim.waypoints = ids;
  if (closed) {
    prim.kind = PrimitiveKind::NoGoRegion;
    prim.points = on_wall;
    r.status = SequenceStatus::NoGo;
    msg << "no-go region with " << on_wall.size() << " corners";
  } else {
    prim.kind = PrimitiveKind::WalledInTube;
    prim.radius_m = params_.tube_radius_m;
    prim.depth_m = params_.tube_depth_m;
    for (const auto& c : on_wall) prim.points.push_back(c - params_.tube_depth_m * plane->normal());
    r.status = SequenceStatus::Tube;
    msg << "walled-in tube through " << on_wall.size() << " way-points, radius " << prim.radius_m * 100
        << " cm, " << prim.depth_m * 100 << " cm behind the surface";
  }
  if (unknown > 0) msg << " (" << unknown << " of " << total << " points along it had no reading)";
  r.message = msg.str();
  r.primitive = prim;
  return r;
}

}  // namespace demoseg::hri
