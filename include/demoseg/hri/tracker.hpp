#pragma once
// Frame-to-frame tracking of the laser spot (docs/hri.md): at most one spot is expected; two accepted
// candidates at once are reported as ambiguous (never a guess between them). A live track gates the next
// frame's candidate: one that jumps outside the gate (which grows with the time since the last sighting) is
// held back for one frame and becomes a new track only if the next frame confirms it, so a one-frame
// distractor cannot move the spot.
#include <optional>

#include <Eigen/Core>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"
#include "demoseg/hri/spot_detector.hpp"
#include "demoseg/hri/spot_point.hpp"

namespace demoseg::hri {

struct TrackerParams {
  double gate_px = 30.0;               ///< gate radius one frame after a sighting, pixels
  double gate_growth_px_per_s = 600.0; ///< the hand's fastest sweep (about 1 m/s at 1.5 m)
  double track_lost_s = 0.5;           ///< a track unseen this long is dropped (no gate any more)
  void validate() const;
};

enum class SpotStatus { Ok, NoSpot, NoDepth, OutOfRange, MultipleSpots, Unconfirmed };
const char* toString(SpotStatus s);

struct TrackedSpot {
  SpotStatus status = SpotStatus::NoSpot;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  ///< valid unless NoSpot / MultipleSpots
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< camera frame, valid when Ok
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  PointerColour colour = PointerColour::Red;
  int track = -1;        ///< track id, new ids after a jump or a loss
  int candidates = 0;    ///< accepted candidates in the frame
  bool ok() const { return status == SpotStatus::Ok; }
  /// A laser spot was seen (whether or not it has a usable 3D point): the pointer is on.
  bool seen() const { return status != SpotStatus::NoSpot && status != SpotStatus::Unconfirmed; }
};

class SpotTracker {
 public:
  explicit SpotTracker(const TrackerParams& params = {}, const SpotPointParams& point_params = {});
  /// One frame at time `t_s` (seconds, increasing).
  TrackedSpot update(double t_s, const SpotDetection& detection, const DepthImage& depth,
                     const CameraIntrinsics& camera);
  void reset();

 private:
  TrackerParams params_;
  SpotPointParams point_params_;
  int next_track_ = 0;
  int track_ = -1;
  double last_t_ = 0;
  Eigen::Vector2d last_pixel_ = Eigen::Vector2d::Zero();
  std::optional<Eigen::Vector2d> tentative_;  ///< an out-of-gate candidate awaiting confirmation
  double tentative_t_ = 0;
};

}  // namespace demoseg::hri
