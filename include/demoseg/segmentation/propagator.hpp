#pragma once
// The segmentation-plane propagator (paper Sect. 4.3-4.5, Fig. 4). Frame 0: RANSAC finds the wall while it
// is intact. Every later frame: register it to a reference frame (the previous one: "naive"; the first
// one: "refined"), carry the plane along, classify every point, fit obstacle primitives and, with feedback,
// replace the plane by the one the matched obstacles lie on.
//
//   Propagator prop(variantParams("odom-refined"));
//   for (each frame) { FrameResult r = prop.process(*cloud, camera, odometry_pose, t); use r.plane, ... }
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <pcl/point_cloud.h>

#include "demoseg/core/image.hpp"
#include "demoseg/core/scan.hpp"
#include "demoseg/registration/preprocess.hpp"
#include "demoseg/registration/registration.hpp"
#include "demoseg/segmentation/classify.hpp"
#include "demoseg/segmentation/feedback.hpp"
#include "demoseg/segmentation/obstacles.hpp"
#include "demoseg/segmentation/wall_plane.hpp"

namespace demoseg {

enum class Strategy { Naive, Refined };

struct PropagatorParams {
  Strategy strategy = Strategy::Refined;
  std::string aligner = "odometry";       ///< a name from initialAlignerNames()
  std::string refiner = "projective-icp"; ///< a name from refinerNames()
  bool feedback = false;
  FeedbackParams feedback_params;
  // A registration is declared lost (the frame keeps the last good reference) when:
  double min_overlap_fraction = 0.25;  ///< of the source samples, projecting onto valid reference pixels
  /// Of the samples that found a reference surface, those consistent with it. Demolition changes much of
  /// the wall against the reference, so this is low on purpose; what must stay is enough unchanged surface.
  double min_inlier_fraction = 0.2;
  std::size_t min_inliers = 300;
  double max_correction_m = 0.2;       ///< refinement moved the initial guess farther than this: divergence
  double max_correction_deg = 10.0;
  std::size_t min_valid_points = 2000; ///< a frame with fewer readings cannot be registered
  // A registered frame is Degraded (docs/segmentation.md, "Status and failures") when:
  /// the registration moved the odometry's guess by more than this many standard deviations of the odometry
  /// prior (in translation or in rotation): an odometry fault (jump, freeze, slip) or a camera that moved on
  /// its mount. 0 disables the check.
  double max_odometry_sigmas = 5.0;
  /// more of the image than this is blind: no reading in windows wider than any projector shadow can be
  /// (`blind_window_px`, full-resolution pixels), beyond what the reference frame had (a dusty, wet or
  /// covered sensor; something closer than its minimum range). 1 disables the check.
  double max_blind_fraction = 0.05;
  int blind_window_px = 40;
  /// more of the registered samples than this lie in front of the reference surface by more than
  /// `occluder_margin_m`: something that was not there stands between the camera and the wall (a person).
  /// Demolition only ever takes surface away. 1 disables the check.
  double max_occluded_fraction = 0.02;
  double occluder_margin_m = 0.05;
  /// A slide of the pose within the wall's plane (an odometry jump, freeze or slip along the wall) leaves the
  /// plane right and the registration blind to it; it shows as this frame's foreground (tubes, edges, bricks)
  /// landing in front of the reference surface. When more than `slide_trigger_fraction` of the samples (and
  /// at least `slide_min_samples`) are in front by `slide_margin_m`, the in-plane shift of at most
  /// `max_slide_m` that removes the most of them is searched; if it explains all but `slide_explained` of
  /// them and is at least `slide_min_m`, the pose is moved by it and the frame is Degraded. 0 disables.
  double max_slide_m = 0.2;
  double slide_trigger_fraction = 0.002;
  std::size_t slide_min_samples = 6;
  double slide_margin_m = 0.02;
  double slide_explained = 0.3;
  double slide_min_m = 0.005;
  /// The odometry is trusted for the motion since the last registered frame, not for the whole way from the
  /// reference: the guess is the last estimate times the odometry increment since then, so an odometry fault
  /// (a jump, a freeze) costs one frame instead of every later one.
  bool chain_odometry = true;
  /// OpenMP threads of the per-pixel stages (preparation, normals, classification). 1 spawns none: the
  /// robot's planner and controller share the CPU, and one core already keeps up with the sensor.
  int threads = 1;
  ScanParams scan;
  WallPlaneParams wall;
  ClassifyParams classify;
  ObstacleParams obstacles;
  RegistrationParams registration;
  /// Propagates `seed` to every randomized stage (RANSAC planes and cylinders, SAC-IA).
  void setSeed(std::uint64_t seed);
};

/// The four variants of the paper's Table 1: "sac-ia", "odom-naive", "odom-naive-nofeedback", "odom-refined".
PropagatorParams variantParams(const std::string& variant);
std::vector<std::string> variantNames();

/// Ok / Feedback: the plane is trusted. Degraded: the plane was registered, but the frame or the odometry
/// showed a fault (docs/segmentation.md, "Status and failures"): it is kept as the best estimate, and a robot
/// should not start a move on it. Lost: registration failed; the plane is only the odometry's guess.
enum class FrameStatus { Ok, Feedback, Lost, Degraded };
const char* toString(FrameStatus s);

struct FrameResult {
  std::size_t index = 0;
  FrameStatus status = FrameStatus::Ok;
  std::string message;              ///< why a frame is lost, or what feedback did
  Plane plane;                      ///< segmentation plane in this frame's camera coordinates
  LabelImage labels;                ///< dataset codes, full resolution
  ClassifyStats counts;
  std::vector<Obstacle> obstacles;  ///< in this frame's camera coordinates
  std::size_t matched_obstacles = 0;
  Pose pose = Pose::Identity();     ///< estimated camera pose relative to frame 0 (camera k -> camera 0)
  Pose initial_guess = Pose::Identity();  ///< the aligner's T_reference_frame
  Pose registration = Pose::Identity();   ///< the refined T_reference_frame
  std::size_t reference_index = 0;
  int icp_iterations = 0;           ///< the refiner's iterations (0 on frame 0)
  double fitness_m = 0.0;           ///< RMS point-to-plane residual against the reference (0 on frame 0)
  double inlier_fraction = 1.0;
  double overlap_fraction = 1.0;
  /// The registration's correction of the odometry guess, in standard deviations of the odometry prior (the
  /// larger of translation and rotation; 0 without odometry or on frame 0).
  double odometry_sigmas = 0.0;
  double blind_fraction = 0.0;     ///< of the image, blind beyond the reference frame (see max_blind_fraction)
  double occluded_fraction = 0.0;  ///< of the registered samples, in front of the reference surface
  double slide_m = 0.0;            ///< the in-plane re-localisation applied (see max_slide_m); 0 if none
  double time_ms = 0.0;
  std::map<std::string, double> stages_ms;
};

class Propagator {
 public:
  explicit Propagator(PropagatorParams params = variantParams("odom-refined"));
  ~Propagator();
  Propagator(Propagator&&) noexcept;
  Propagator& operator=(Propagator&&) noexcept;

  /// Processes the next frame (an organized cloud on the `camera` grid, with its odometry pose,
  /// camera-to-world). Throws DataError if the first frame has no wall plane; later failures are a `Lost`
  /// status, never an exception. Explicitly instantiated for pcl::PointXYZ and pcl::PointXYZRGB.
  template <typename PointT>
  FrameResult process(const pcl::PointCloud<PointT>& cloud, const CameraIntrinsics& camera,
                      const Pose& odometry = Pose::Identity(), double timestamp = 0.0);
  /// The same from a raw depth image (the fast path: back-projection and preparation in one pass into
  /// buffers the propagator keeps, so a frame-rate loop allocates nothing for its point arrays).
  FrameResult process(const DepthImage& depth, const CameraIntrinsics& camera, const Pose& odometry = Pose::Identity(),
                      double timestamp = 0.0);
  /// The same, on an already prepared view.
  FrameResult process(ScanView view);

  /// Forgets every frame; the next one is a first frame again.
  void reset();
  std::size_t framesProcessed() const;
  const PropagatorParams& params() const;
  /// The obstacles of the world model (found on frame 0), in frame-0 coordinates.
  const std::vector<Obstacle>& worldObstacles() const;

 private:
  FrameResult processView(ScanView& view);
  struct State;
  std::unique_ptr<State> s_;
};

/// On-plane points of a frame, subsampled every `step` pixels, mapped by T: what grows the wall region as
/// new parts of the wall come into view (only on-plane points: behind the plane lies the floor beyond it).
std::vector<Eigen::Vector3d> wallSurface(const ScanView& view, const Plane& plane, const ClassifyParams& params,
                                         const DepthNoiseModel& noise, const Pose& T = Pose::Identity(), int step = 8);

/// First-frame logic on a single organized cloud: plane, labels and obstacles (`demoseg segment --cloud`).
template <typename PointT>
FrameResult segmentSingle(const pcl::PointCloud<PointT>& cloud, const CameraIntrinsics& camera,
                          const PropagatorParams& params = variantParams("odom-refined"));

}  // namespace demoseg
