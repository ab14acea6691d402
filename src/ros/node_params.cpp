#include "node_params.hpp"

#include <functional>
#include <vector>

#include "demoseg/core/error.hpp"

namespace demoseg::ros1 {
namespace {

// One binding per parameter: read with the current (library default) value, then written back.
class Binder {
 public:
  explicit Binder(ros::NodeHandle& nh) : nh_(nh) {}

  void bind(const std::string& name, double& v) {
    nh_.param(name, v, v);
    nh_.setParam(name, v);
  }
  void bind(const std::string& name, bool& v) {
    nh_.param(name, v, v);
    nh_.setParam(name, v);
  }
  void bind(const std::string& name, int& v) {
    nh_.param(name, v, v);
    nh_.setParam(name, v);
  }
  void bind(const std::string& name, std::string& v) {
    nh_.param(name, v, v);
    nh_.setParam(name, v);
  }
  template <typename U>  // std::size_t, std::uint64_t: XML-RPC has 32-bit ints only
  void bindCount(const std::string& name, U& v) {
    int i = static_cast<int>(v);
    nh_.param(name, i, i);
    if (i < 0) throw ParameterError("~" + name + " = " + std::to_string(i) + ": must be >= 0");
    v = static_cast<U>(i);
    nh_.setParam(name, i);
  }

 private:
  ros::NodeHandle& nh_;
};

void bindPropagator(Binder& b, PropagatorParams& p) {
  b.bind("feedback", p.feedback);
  b.bind("aligner", p.aligner);
  b.bind("refiner", p.refiner);
  b.bind("min_overlap_fraction", p.min_overlap_fraction);
  b.bind("min_inlier_fraction", p.min_inlier_fraction);
  b.bindCount("min_inliers", p.min_inliers);
  b.bind("max_correction_m", p.max_correction_m);
  b.bind("max_correction_deg", p.max_correction_deg);
  b.bindCount("min_valid_points", p.min_valid_points);
  b.bind("threads", p.threads);

  auto& f = p.feedback_params;
  b.bind("feedback/min_obstacles", f.min_obstacles);
  b.bind("feedback/min_spread_m", f.min_spread_m);
  b.bind("feedback/max_angle_deg", f.max_angle_deg);
  b.bind("feedback/max_offset_m", f.max_offset_m);
  b.bind("feedback/match_axis_m", f.match_axis_m);
  b.bind("feedback/match_angle_deg", f.match_angle_deg);
  b.bind("feedback/match_radius_m", f.match_radius_m);

  auto& s = p.scan;
  b.bind("scan/min_range_m", s.min_range_m);
  b.bind("scan/max_range_m", s.max_range_m);
  b.bind("scan/level_scale", s.level_scale);
  b.bind("scan/normal_radius_m", s.normal_radius_m);
  b.bind("scan/max_curvature", s.max_curvature);
  b.bindCount("scan/max_samples", s.max_samples);
  b.bind("scan/initial_leaf_m", s.initial_leaf_m);

  auto& w = p.wall;
  b.bind("wall/candidate_band_m", w.candidate_band_m);
  b.bind("wall/refine_k_sigma", w.refine_k_sigma);
  b.bind("wall/refine_floor_m", w.refine_floor_m);
  b.bind("wall/iterations", w.iterations);
  b.bind("wall/max_candidates", w.max_candidates);
  b.bind("wall/min_support_fraction", w.min_support_fraction);
  b.bindCount("wall/min_support_points", w.min_support_points);
  b.bind("wall/max_facing_angle_deg", w.max_facing_angle_deg);
  b.bind("wall/central_window", w.central_window);
  b.bind("wall/min_central_coverage", w.min_central_coverage);

  auto& c = p.classify;
  b.bind("classify/k_sigma", c.k_sigma);
  b.bind("classify/plane_sigma_m", c.plane_sigma_m);
  b.bind("classify/max_obstacle_height_m", c.max_obstacle_height_m);
  b.bind("classify/max_wall_depth_m", c.max_wall_depth_m);
  b.bind("classify/obstacle_region_margin_m", c.obstacle_region_margin_m);
  b.bind("classify/wall_region_margin_m", c.wall_region_margin_m);
  b.bind("classify/remove_isolated", c.remove_isolated);

  auto& o = p.obstacles;
  b.bind("obstacles/step_px", o.step_px);
  b.bind("obstacles/cluster_gap_m", o.cluster_gap_m);
  b.bindCount("obstacles/min_cluster_points", o.min_cluster_points);
  b.bind("obstacles/normal_radius_m", o.normal_radius_m);
  b.bind("obstacles/min_radius_m", o.min_radius_m);
  b.bind("obstacles/max_radius_m", o.max_radius_m);
  b.bind("obstacles/inlier_k_sigma", o.inlier_k_sigma);
  b.bind("obstacles/inlier_floor_m", o.inlier_floor_m);
  b.bind("obstacles/max_normal_angle_deg", o.max_normal_angle_deg);
  b.bind("obstacles/ransac_iterations", o.ransac_iterations);
  b.bind("obstacles/ransac_min_iterations", o.ransac_min_iterations);
  b.bind("obstacles/ransac_confidence", o.ransac_confidence);
  b.bind("obstacles/min_inlier_fraction", o.min_inlier_fraction);
  b.bind("obstacles/max_cylinders_per_cluster", o.max_cylinders_per_cluster);

  auto& r = p.registration;
  b.bind("registration/narf_support_m", r.narf_support_m);
  b.bind("registration/sac_min_sample_distance_m", r.sac_min_sample_distance_m);
  b.bind("registration/sac_max_correspondence_m", r.sac_max_correspondence_m);
  b.bind("registration/sac_iterations", r.sac_iterations);
  b.bind("registration/sac_correspondence_randomness", r.sac_correspondence_randomness);
  b.bind("registration/icp_max_iterations", r.icp_max_iterations);
  b.bind("registration/icp_max_correspondence_m", r.icp_max_correspondence_m);
  b.bind("registration/icp_min_correspondence_m", r.icp_min_correspondence_m);
  b.bind("registration/icp_convergence_translation_m", r.icp_convergence_translation_m);
  b.bind("registration/icp_convergence_rotation_rad", r.icp_convergence_rotation_rad);
  b.bind("registration/robust_k_sigma", r.robust_k_sigma);
  b.bind("registration/odom_translation_sigma_min_m", r.odom_translation_sigma_min_m);
  b.bind("registration/odom_translation_sigma_per_m", r.odom_translation_sigma_per_m);
  b.bind("registration/odom_rotation_sigma_min_rad", r.odom_rotation_sigma_min_rad);
  b.bind("registration/odom_rotation_sigma_per_m", r.odom_rotation_sigma_per_m);
}

}  // namespace

NodeConfig readNodeConfig(ros::NodeHandle& pnh) {
  NodeConfig c;
  Binder b(pnh);
  b.bind("variant", c.variant);
  c.propagator = variantParams(c.variant);  // throws ParameterError naming the known variants
  // The tool's default seed (demoseg segment --seed 42), so that the node and the tool agree frame by frame.
  int seed = 42;
  pnh.param("seed", seed, seed);
  if (seed < 0) throw ParameterError("~seed = " + std::to_string(seed) + ": must be >= 0");
  pnh.setParam("seed", seed);
  c.propagator.setSeed(static_cast<std::uint64_t>(seed));
  bindPropagator(b, c.propagator);

  b.bind("cloud_topic", c.cloud_topic);
  b.bind("camera_info_topic", c.camera_info_topic);
  b.bind("odometry", c.odometry);
  if (c.odometry != "tf" && c.odometry != "topic")
    throw ParameterError("~odometry = '" + c.odometry + "': expected 'tf' or 'topic'");
  b.bind("odom_topic", c.odom_topic);
  b.bind("odom_frame", c.odom_frame);
  b.bind("tf_timeout_s", c.tf_timeout_s);
  b.bind("tf_cache_s", c.tf_cache_s);
  b.bind("odom_max_dt_s", c.odom_max_dt_s);
  b.bind("master_check_s", c.master_check_s);
  if (c.tf_timeout_s < 0 || c.tf_cache_s <= 0 || c.odom_max_dt_s <= 0 || c.master_check_s <= 0)
    throw ParameterError("~tf_timeout_s must be >= 0, ~tf_cache_s, ~odom_max_dt_s and ~master_check_s > 0");
  b.bind("markers/plane_size_m", c.markers.plane_size_m);
  b.bind("keep_frame_buffers", c.keep_frame_buffers);

  auto& d = c.designation;
  b.bind("designation/enabled", d.enabled);
  b.bind("designation/ack_sound", c.ack_sound);
  b.bind("designation/dwell/time_s", d.params.dwell.time_s);
  b.bind("designation/dwell/radius_m", d.params.dwell.radius_m);
  b.bind("designation/dwell/max_dropout_s", d.params.dwell.max_dropout_s);
  b.bind("designation/gesture/sequence_gap_s", d.params.gesture.sequence_gap_s);
  b.bind("designation/gesture/close_radius_m", d.params.gesture.close_radius_m);
  b.bind("designation/gesture/tube_radius_m", d.params.gesture.tube_radius_m);
  b.bind("designation/gesture/tube_depth_m", d.params.gesture.tube_depth_m);
  try {
    d.params.validate();
  } catch (const ParameterError& e) {
    throw ParameterError(std::string("~designation/*: ") + e.what());
  }

  c.camera_from_params = pnh.hasParam("camera/fx");
  if (c.camera_from_params) {
    b.bind("camera/width", c.camera.width);
    b.bind("camera/height", c.camera.height);
    b.bind("camera/fx", c.camera.fx);
    b.bind("camera/fy", c.camera.fy);
    b.bind("camera/cx", c.camera.cx);
    b.bind("camera/cy", c.camera.cy);
    c.camera.validate("~camera/*");
  }
  return c;
}

}  // namespace demoseg::ros1
