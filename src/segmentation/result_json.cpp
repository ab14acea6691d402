#include "demoseg/segmentation/result_json.hpp"

#include <nlohmann/json.hpp>

namespace demoseg {
namespace {

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json obstacles(const std::vector<Obstacle>& obs) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& o : obs) {
    if (o.type == Obstacle::Type::Cylinder) {
      a.push_back({{"type", "cylinder"}, {"point", vec(o.cylinder.point)}, {"direction", vec(o.cylinder.direction)},
                   {"radius", o.cylinder.radius}, {"length", o.cylinder.length}, {"points", o.points},
                   {"rms", o.rms_m}});
    } else {
      nlohmann::json axes = nlohmann::json::array();
      for (int c = 0; c < 3; ++c) axes.push_back(vec(o.box.axes.col(c)));
      a.push_back({{"type", "box"}, {"center", vec(o.box.center)}, {"axes", axes},
                   {"half_extents", vec(o.box.half_extents)}, {"points", o.points}});
    }
  }
  return a;
}

}  // namespace

std::string obstaclesToJson(const std::vector<Obstacle>& obs, int indent) { return obstacles(obs).dump(indent); }

std::string frameToJson(const FrameResult& r, int indent) {
  nlohmann::json j;
  j["index"] = r.index;
  j["status"] = toString(r.status);
  if (!r.message.empty()) j["message"] = r.message;
  const auto& c = r.plane.coeffs;
  j["plane"] = {c[0], c[1], c[2], c[3]};
  j["obstacles"] = obstacles(r.obstacles);
  const auto t = poseToTum(r.pose);
  j["pose"] = {t[0], t[1], t[2], t[3], t[4], t[5], t[6]};
  j["time_ms"] = r.time_ms;
  j["stages_ms"] = r.stages_ms;
  j["fitness"] = r.fitness_m;
  j["icp_iterations"] = r.icp_iterations;
  j["inlier_fraction"] = r.inlier_fraction;
  j["overlap_fraction"] = r.overlap_fraction;
  j["odometry_sigmas"] = r.odometry_sigmas;
  j["blind_fraction"] = r.blind_fraction;
  j["occluded_fraction"] = r.occluded_fraction;
  j["slide_m"] = r.slide_m;
  j["matched_obstacles"] = r.matched_obstacles;
  j["reference"] = r.reference_index;
  j["labels"] = {{"wall", r.counts.wall}, {"obstacle", r.counts.obstacle}, {"other", r.counts.other}};
  return j.dump(indent);
}

}  // namespace demoseg
