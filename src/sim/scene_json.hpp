#pragma once
// Internal: the parts of scene.json every scenario writes (docs/simulator.md, "scene.json").
#include <nlohmann/json.hpp>

#include "demoseg/sim/scenario.hpp"

namespace demoseg::sim::detail {

inline nlohmann::json vec3(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

inline nlohmann::json cylinderJson(const Cylinder& c, int id) {
  return {{"type", "cylinder"}, {"id", id},           {"point", vec3(c.point)}, {"direction", vec3(c.direction)},
          {"radius", c.radius}, {"length", c.length}};
}

inline nlohmann::json poseJson(const Pose& T) {
  const auto v = poseToTum(T);
  return nlohmann::json::array({v[0], v[1], v[2], v[3], v[4], v[5], v[6]});
}

/// generator, scenario, seed, frames, world_frame, plane, obstacles, sensor, robot, base poses, steps.
inline nlohmann::json commonSceneJson(const Scenario& s, const SceneContext& ctx, const std::vector<StepRecord>& steps) {
  nlohmann::json j;
  j["generator"] = "demoseg simulate";
  j["scenario"] = s.name();
  j["seed"] = ctx.seed;
  j["frames"] = ctx.frames;
  j["units"] = "metres, radians; poses [tx,ty,tz,qx,qy,qz,qw] camera-to-world";
  j["world_frame"] = "x right along the wall, y down (gravity), z from the robot toward the wall; origin on the "
                     "floor at the middle of the intact wall's front face";
  j["plane"] = nlohmann::json::array({s.truePlane().coeffs[0], s.truePlane().coeffs[1], s.truePlane().coeffs[2],
                                      s.truePlane().coeffs[3]});
  nlohmann::json obstacles = nlohmann::json::array();
  const auto cyl = s.obstacles();
  for (std::size_t i = 0; i < cyl.size(); ++i) obstacles.push_back(cylinderJson(cyl[i], static_cast<int>(i)));
  j["obstacles"] = obstacles;
  const KinectParams& k = ctx.kinect;
  j["sensor"] = {{"model", "Kinect v1 (Khoshelham & Elberink 2012)"},
                 {"baseline_m", k.baseline_m},
                 {"projector_offset", "camera +x"},
                 {"min_range_m", k.min_range_m},
                 {"max_range_m", k.max_range_m},
                 {"sigma_coeff_per_m", k.sigma_coeff_per_m},
                 {"disparity_noise_px", k.disparityNoisePx()},
                 {"disparity_step_px", k.disparity_step_px},
                 {"grazing_start_deg", k.grazing_start_deg},
                 {"grazing_limit_deg", k.grazing_limit_deg},
                 {"edge_disparity_px", k.edge_disparity_px},
                 {"edge_dropout", k.edge_dropout},
                 {"random_dropout", k.random_dropout}};
  j["robot"] = {{"T_base_camera", poseJson(ctx.robot.T_base_camera)},
                {"speed_mps", ctx.robot.speed_mps},
                {"dwell_s", ctx.robot.dwell_s},
                {"odometry_scale_error_range", {ctx.robot.scale_error_min, ctx.robot.scale_error_max}},
                {"odometry_yaw_walk_rad_per_sqrt_m", ctx.robot.odom_yaw_walk_rad_per_sqrt_m}};
  nlohmann::json st = nlohmann::json::array();
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const StepRecord& r = steps[i];
    nlohmann::json e = {{"frame", r.frame},
                        {"removed_volume_m3", r.removed_volume_m3},
                        {"cumulative_removed_volume_m3", r.cumulative_removed_volume_m3}};
    if (s.name() == "mockup") e["removed_bricks"] = r.removed_bricks;
    else e["max_depth_m"] = r.max_depth_m;
    if (r.removed_volume_in_view_m3 >= 0) e["removed_volume_in_view_m3"] = r.removed_volume_in_view_m3;
    if (i < ctx.true_base.size()) {
      const BasePose& t = ctx.true_base[i];
      const BasePose& o = ctx.odometry_base[i];
      e["base_true"] = {t.x, t.z, t.yaw};
      e["base_odometry"] = {o.x, o.z, o.yaw};
    }
    st.push_back(e);
  }
  j["steps"] = st;
  return j;
}

}  // namespace demoseg::sim::detail
