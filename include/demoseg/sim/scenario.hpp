#pragma once
// A scenario is a world that changes between snapshots (demolition, excavation) plus where the robot stands
// and how it relocates. The simulator (simulate.hpp) drives it: at every step the scenario changes the world
// from where the robot truly stands, plans the next sideways move from what odometry believes, and finally
// describes its ground truth as scene.json (docs/simulator.md).
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "demoseg/core/types.hpp"
#include "demoseg/sim/geometry.hpp"
#include "demoseg/sim/kinect.hpp"
#include "demoseg/sim/random.hpp"
#include "demoseg/sim/robot.hpp"

namespace demoseg::sim {

/// What changed in the world just before frame `frame` was taken.
struct StepRecord {
  int frame = 0;
  std::vector<int> removed_bricks;          ///< brick ids pushed out (mockup)
  double removed_volume_m3 = 0;             ///< wall volume removed since the previous frame
  double cumulative_removed_volume_m3 = 0;  ///< since frame 0
  double max_depth_m = 0;                   ///< deepest point of the excavation (height-field scenarios)
  /// The part of removed_volume_m3 on wall that both this frame and the previous one image (inside both
  /// cameras' frusta; occlusion by tubes is not excluded): what a diff of the two frames can measure at
  /// best. Set by simulate() for height-field scenarios; negative where not computed.
  double removed_volume_in_view_m3 = -1;
};

/// Run-level facts every scenario writes into scene.json.
struct SceneContext {
  std::uint64_t seed = 0;
  int frames = 0;
  KinectParams kinect;
  RobotParams robot;
  std::vector<BasePose> true_base, odometry_base;  ///< per frame
};

class Scenario {
 public:
  virtual ~Scenario() = default;
  virtual std::string name() const = 0;
  /// The world as it is now (after the last advance()).
  virtual const Scene& scene() const = 0;
  /// The intact wall's front face, world frame, normal toward the robot.
  virtual Plane truePlane() const = 0;
  virtual std::vector<Cylinder> obstacles() const = 0;
  virtual BasePose startPose() const = 0;
  virtual RobotParams robotParams() const = 0;
  /// Changes the world before frame `frame` (>= 1) is taken, working from the true base pose.
  virtual StepRecord advance(int frame, const BasePose& true_base, Rng& rng) = 0;
  /// Sideways move (metres along the base x axis) to make before frame `frame`, from the odometry pose;
  /// 0 for a static camera.
  virtual double plannedMove(int frame, const BasePose& odometry_base, Rng& rng) = 0;
  /// The whole scene.json text, given the run's per-frame records.
  virtual std::string sceneJson(const SceneContext& context, const std::vector<StepRecord>& steps) const = 0;
  /// The volume the last advance() removed where in_view(surface before, surface after) holds (world
  /// points of the wall's surface at each removed spot); nullopt for scenarios without a height field.
  virtual std::optional<double> lastRemovedVolumeWhere(
      const std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)>& /*in_view*/) const {
    return std::nullopt;
  }
};

/// "mockup", "excavation", "volume-pair", "designation".
std::vector<std::string> scenarioNames();
/// Frames that `name` makes by default (mockup 30, excavation 12, volume-pair 2, designation 900 = 30 s).
int defaultFrames(const std::string& name);
/// Throws ParameterError for an unknown name, listing the known ones.
std::unique_ptr<Scenario> makeScenario(const std::string& name, std::uint64_t seed);

/// Shared relocation policy of the moving scenarios: sideways moves of `step_min_m`..`step_max_m` that sweep
/// back and forth within +-`half_range_m` of x = 0, as the paper's robot shifts along the wall to reach new
/// bricks (Sect. 6.1).
struct SweepPlan {
  double step_min_m = 0.02, step_max_m = 0.05, half_range_m = 0.15;
  int direction = 1;
  double next(double x_m, Rng& rng);
};

}  // namespace demoseg::sim
