#pragma once
// Excavation scenarios (issue 3, item 5): a solid wall whose front surface is dug away. The paper could not
// build this (Sect. 7: "impossibility to model volumetric aspects"; the volumetric diff was tested on a
// separate static mock-up), which is exactly what "volume-pair" stands in for.
//
// A dig is a capsule-shaped smooth hollow: depth(x, y) = depth_m * (1 - (r / radius_m)^2)^2 for r < radius_m,
// r the distance from (x, y) to the segment a-b on the wall (a == b: a round crater; a != b: a trench). The
// profile is C1 at the rim, so the dug wall has no creases a plane fit could latch onto. Digs add up where
// they overlap, and the sum saturates smoothly toward cap_m (the wall is only so thick where it is worked).
#include <vector>

#include "demoseg/sim/scenario.hpp"

namespace demoseg::sim {

struct Dig {
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();  ///< world (x, y) of the segment
  double radius_m = 0.05;
  double depth_m = 0.02;
  int frame = 1;  ///< first frame in which it is dug (its parameters may grow later, for the trench)

  double depthAt(double x, double y) const;
  /// Closed-form volume of one dig on its own: depth * (pi r^2 / 3 + |b - a| * 16 r / 15).
  double volume() const;
};

struct ExcavationParams {
  // The dug region (world x, y); digs stay inside it, and the height-field grid covers it with a margin.
  double region_x_min = -0.55, region_x_max = 0.55, region_y_min = -0.68, region_y_max = -0.05;
  double cell_m = 0.002;          ///< height-field node spacing (smaller than a Kinect pixel at 0.85 m: 1.5 mm)
  double linear_until_m = 0.06;   ///< digs add exactly up to this total depth ...
  double cap_m = 0.085;           ///< ... then saturate smoothly toward this ("up to about 8 cm")
  int craters_min = 5, craters_max = 6;       ///< new craters per step
  double crater_radius_min_m = 0.07, crater_radius_max_m = 0.16;
  double crater_depth_min_m = 0.015, crater_depth_max_m = 0.04;
  // The trench: horizontal, lengthened and deepened at every step.
  double trench_y_m = -0.26, trench_x_start_m = -0.45, trench_radius_m = 0.05;
  double trench_growth_min_m = 0.05, trench_growth_max_m = 0.09, trench_deepen_m = 0.012, trench_depth_max_m = 0.06;
  double standoff_m = 0.85, camera_height_m = 0.36, camera_forward_m = 0.10, camera_target_height_m = 0.32;
  SweepPlan sweep;
};

/// "excavation" (progressive, moving robot) and "volume-pair" (static camera, frame 0 intact, frame 1 with
/// three disjoint digs of exactly known volume).
class ExcavationScenario : public Scenario {
 public:
  enum class Mode { Progressive, VolumePair };
  ExcavationScenario(std::uint64_t seed, Mode mode, const ExcavationParams& params = {});

  std::string name() const override { return mode_ == Mode::Progressive ? "excavation" : "volume-pair"; }
  const Scene& scene() const override { return scene_; }
  Plane truePlane() const override { return Plane(Eigen::Vector3d(0, 0, -1), 0.0); }
  std::vector<Cylinder> obstacles() const override;
  BasePose startPose() const override;
  RobotParams robotParams() const override;
  StepRecord advance(int frame, const BasePose& true_base, Rng& rng) override;
  double plannedMove(int frame, const BasePose& odometry_base, Rng& rng) override;
  std::string sceneJson(const SceneContext& context, const std::vector<StepRecord>& steps) const override;
  std::optional<double> lastRemovedVolumeWhere(
      const std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)>& in_view) const override;

  const HeightFieldWall& wall() const { return wall_; }
  const std::vector<Dig>& digs() const { return digs_; }
  /// Sum of the digs' closed-form volumes: the exact removed volume when digs are disjoint and below
  /// linear_until_m (volume-pair), an over-estimate otherwise.
  double analyticVolume() const;
  /// The saturating sum (identity below linear_until_m, C1, tending to cap_m).
  double saturate(double raw_depth_m) const;

 private:
  void rasterize();
  void rebuildScene();

  ExcavationParams params_;
  Mode mode_;
  std::vector<Dig> digs_;
  int trench_ = -1;  // index of the trench in digs_
  HeightFieldWall wall_;
  std::vector<double> depth_before_step_;  // the height field before the last advance()
  std::vector<Tube> tubes_;
  std::vector<Box> room_;
  Scene scene_;
};

}  // namespace demoseg::sim
