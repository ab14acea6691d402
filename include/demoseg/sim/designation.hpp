#pragma once
// Scenario "designation" (issue 8, item 1; paper Sect. 5, Fig. 7): the intact mock-up wall with walled-in
// tubes hidden behind the bricks' front faces (ground truth only: no ray ever sees them), a supervisor
// standing 1.5-3 m from the wall beside the robot with a red (650 nm) or green (532 nm) laser pointer, and
// scripted designation episodes: switch on, move to a target, dwell until the acknowledgement (T plus a
// reaction time), move on, sometimes pause on the way for less than a dwell, switch off between sequences.
// Hand tremor is an angular jitter of the beam. The robot stands still, so the Kinect's background renders
// once and the spot is composited into each 30 Hz frame: a Gaussian core that clips to white and a halo of
// the laser's colour, both growing with distance. Distractors: specular highlights on the tubes, a red
// toolbox, frames with no spot. See docs/simulator.md ("Scenario designation").
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "demoseg/core/image.hpp"
#include "demoseg/sim/kinect.hpp"
#include "demoseg/sim/mockup.hpp"
#include "demoseg/sim/scenario.hpp"

namespace demoseg::sim {

enum class LaserColour { Red650, Green532 };

/// The spot as the colour camera sees it. A pointer's beam leaves the aperture with radius beam_radius_m and
/// spreads by divergence_rad (full angle); on the sensor it is blurred by the lens and demosaicing. The light
/// the surface scatters around it (the halo) spreads a few millimetres beyond the beam.
struct SpotOptics {
  double beam_radius_m = 0.0015;   ///< 1/e^2 radius at the aperture
  double divergence_rad = 1.0e-3;  ///< full angle: the radius grows by 0.5 mm per metre
  double psf_px = 0.7;             ///< sigma of the camera's blur, pixels
  double core_peak = 40.0;         ///< core peak irradiance over full scale at the reference spot (see .cpp)
  double halo_sigma_m = 0.004;     ///< halo sigma on the surface for a point-like beam ...
  double halo_per_beam = 1.5;      ///< ... plus this times the beam radius
  double halo_peak = 0.9;          ///< halo peak in the laser's channel over full scale (on a mid-grey wall)
};

/// Per-channel response of the colour camera (R, G, B) to the laser's light: a Bayer sensor's channels
/// overlap, so a red beam still reaches G and B a little, enough to clip them in the core.
std::array<double, 3> laserChannelWeights(LaserColour c);

struct SpotAppearance {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double core_sigma_px = 1, halo_sigma_px = 3;
  double core_peak = 0, halo_peak = 0;  ///< in units of full scale (255 levels), before the channel weights
  std::array<double, 3> weights{1, 0, 0};
};

/// Adds the spot to `img` in place (the window it can reach only), clipping each channel at 255.
void compositeSpot(RgbImage* img, const SpotAppearance& spot);
/// The same, evaluated at every pixel: the slow reference for the benchmark and the tests.
void compositeSpotFullFrame(RgbImage* img, const SpotAppearance& spot);

struct DesignationParams {
  double camera_standoff_m = 1.5;   ///< Kinect to the wall's front face (the robot backs off to watch)
  double frame_rate_hz = 30.0;
  double tremor_rms_rad = 2.0e-3;   ///< hand tremor: RMS angular jitter of the beam per axis
  double tremor_correlation = 0.5;  ///< frame-to-frame correlation of the jitter (AR(1) at the frame rate)
  double dwell_time_s = 2.5;        ///< T the supervisor waits for (the detector's), plus a reaction time
  double dwell_radius_m = 0.015;    ///< R, for the ground truth's dwell start (the true spot enters R)
  int laser = -1;                   ///< -1: drawn from the seed; 0: red 650 nm; 1: green 532 nm
  double supervisor_min_m = 1.5, supervisor_max_m = 3.0;  ///< supervisor's distance from the wall
  bool distractors = true;          ///< specular highlights on the tubes and the red toolbox
  int depth_variants = 4;           ///< independent depth renders the frames cycle through (sensor noise)
  SpotOptics optics;
  KinectParams kinect;
  void validate() const;
};

struct DwellTruth {
  int index = 0, sequence = 0;
  Eigen::Vector3d target_world = Eigen::Vector3d::Zero();   ///< where the tremor-free beam hits the wall
  Eigen::Vector3d target_camera = Eigen::Vector3d::Zero();
  /// The dwell's start by its definition applied to the true spot: from here the spot (tremor included) stays
  /// within dwell_radius_m of the target, apart from excursions or blinks shorter than 200 ms.
  double start_s = 0;
  double enter_s = 0;   ///< the tremor-free spot comes within dwell_radius_m of the target
  double arrive_s = 0;  ///< the hand stops
  double end_s = 0;     ///< the hand moves on
  bool complete = true; ///< the whole dwell is within the frames
};

struct SequenceTruth {
  bool closed = false;      ///< a no-go polygon (returns to its first target) or a tube (open)
  int tube = -1;            ///< walled-in tube id for an open sequence
  std::vector<int> dwells;  ///< DwellTruth indices
  std::vector<Eigen::Vector3d> polygon;  ///< closed: the corners on the wall, world frame
};

struct SpotTruth {
  bool on = false;       ///< the pointer is on and its beam hits something
  bool visible = false;  ///< ... and the camera sees that point, inside the image
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  Eigen::Vector3d world = Eigen::Vector3d::Zero(), camera = Eigen::Vector3d::Zero();
  int dwell = -1;        ///< the dwell the hand is in, -1 in transit, pauses and off
  bool pause = false;    ///< a pause on the way (shorter than a dwell)
};

/// The static scene for `makeScenario("designation")`: the intact mock-up seen from camera_standoff_m, plus
/// the red toolbox. Nothing changes between frames.
class DesignationScenario : public Scenario {
 public:
  explicit DesignationScenario(std::uint64_t seed, const DesignationParams& params = {});
  std::string name() const override { return "designation"; }
  const Scene& scene() const override { return scene_; }
  Plane truePlane() const override { return mockup_.truePlane(); }
  std::vector<Cylinder> obstacles() const override { return mockup_.obstacles(); }
  BasePose startPose() const override { return mockup_.startPose(); }
  RobotParams robotParams() const override { return mockup_.robotParams(); }
  StepRecord advance(int frame, const BasePose&, Rng&) override;
  double plannedMove(int, const BasePose&, Rng&) override { return 0.0; }
  std::string sceneJson(const SceneContext& context, const std::vector<StepRecord>& steps) const override;

  const MockupScenario& mockup() const { return mockup_; }
  const std::vector<WalledInTube>& walledInTubes() const { return walled_in_; }
  /// Whether a point on the wall's face is a good designation target: on the wall, clear of the visible tubes.
  bool targetClear(double x, double y) const;

 private:
  MockupScenario mockup_;
  std::vector<WalledInTube> walled_in_;
  Box toolbox_;
  Scene scene_;
};

/// One scripted designation run: the background once, then per frame the spot and its ground truth.
class DesignationEpisode {
 public:
  DesignationEpisode(std::uint64_t seed, int frames, const DesignationParams& params = {});
  /// The supervisor designating the walled-in tubes of `wall` to a robot that already stands in front of it
  /// (the closed loop, `demoseg demolish --designation`): the camera is the robot's (`T_world_camera`, with
  /// params.kinect its Kinect), the scene is the wall as it stands now, and the script is one pass: each
  /// walled-in tube once (an open sequence), then one no-go region if `no_go_region`; frames() is its length.
  /// The wall must outlive the episode and not change while it is used (the robot stands still).
  DesignationEpisode(std::uint64_t seed, const MockupScenario& wall, const Pose& T_world_camera,
                     const DesignationParams& params = {}, bool no_go_region = true);
  int frames() const { return static_cast<int>(truth_.size()); }
  double time(int k) const { return k / params_.frame_rate_hz; }
  const SpotTruth& truth(int k) const { return truth_.at(k); }
  const std::vector<DwellTruth>& dwells() const { return dwells_; }
  const std::vector<SequenceTruth>& sequences() const { return sequences_; }
  /// The standalone episode's scenario; throws DataError for an episode on a given wall.
  const DesignationScenario& scenario() const;
  const Scene& scene() const { return *scene_; }
  const MockupScenario& wall() const { return *wall_; }
  const std::vector<WalledInTube>& walledInTubes() const { return *tubes_; }
  const DesignationParams& params() const { return params_; }
  LaserColour laser() const { return laser_; }
  Eigen::Vector3d supervisor() const { return hand_; }
  const Pose& camera() const { return T_world_camera_; }
  const CameraIntrinsics& intrinsics() const { return params_.kinect.camera; }

  const RgbImage& background() const { return background_; }
  const LabelImage& labels() const { return labels_; }
  const DepthImage& depth(int k) const { return depth_.at(static_cast<std::size_t>(k) % depth_.size()); }
  /// Frame k's RGB image: the background with the spot composited (when visible).
  void render(int k, RgbImage* out) const;
  SpotAppearance appearance(int k) const;
  /// The whole scene.json text (the mock-up's plus "designation" and "walled_in_tubes").
  std::string sceneJson() const;

 private:
  void setUp(int frames, bool no_go_region);
  void script(Rng& rng, int frames, bool no_go_region);
  void addSpecularHighlights();
  DesignationParams params_;
  std::uint64_t seed_;
  std::shared_ptr<const DesignationScenario> own_;  ///< the standalone episode's scene, else null
  const MockupScenario* wall_ = nullptr;
  const Scene* scene_ = nullptr;
  const std::vector<WalledInTube>* tubes_ = nullptr;
  LaserColour laser_ = LaserColour::Red650;
  Eigen::Vector3d hand_ = Eigen::Vector3d::Zero();
  Pose T_world_camera_ = Pose::Identity();
  RgbImage background_;
  LabelImage labels_;
  std::vector<DepthImage> depth_;
  std::vector<SpotTruth> truth_;
  std::vector<DwellTruth> dwells_;
  std::vector<SequenceTruth> sequences_;
};

struct SimulateParams;
struct SimulateResult;
/// simulate() for the designation scenario: writes the episode as a dataset (docs/simulator.md).
SimulateResult simulateDesignation(const SimulateParams& params, const std::function<void(int)>& progress);

}  // namespace demoseg::sim
