#include "demoseg/hri/designation_json.hpp"

#include <nlohmann/json.hpp>

namespace demoseg::hri {
namespace {
nlohmann::json vec(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }
}  // namespace

std::string waypointToJson(const Waypoint& w) {
  return nlohmann::json{{"index", w.index},        {"point", vec(w.point)}, {"time", w.time_s},
                        {"dwell_start", w.dwell_start_s}, {"frame", w.frame}, {"samples", w.samples}}
      .dump();
}

std::string primitiveToJson(const DesignatedPrimitive& p) {
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& q : p.points) pts.push_back(vec(q));
  const auto& c = p.plane.coeffs;
  nlohmann::json j = {{"type", p.kind == PrimitiveKind::WalledInTube ? "capsule_chain" : "polygon"},
                      {"kind", toString(p.kind)},
                      {"plane", {c[0], c[1], c[2], c[3]}},
                      {"waypoints", p.waypoints}};
  if (p.kind == PrimitiveKind::WalledInTube) {
    j["axis"] = pts;
    j["radius"] = p.radius_m;
    j["depth"] = p.depth_m;
  } else {
    j["vertices"] = pts;
  }
  return j.dump();
}

}  // namespace demoseg::hri
