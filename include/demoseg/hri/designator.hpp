#pragma once
// The whole designation pipeline for one frame at a time (paper Sect. 5; docs/hri.md): detect the laser spot
// in the registered RGB image, give it a 3D point from the registered depth, track it, form dwell way-points
// (acknowledged with a tone) and turn their sequences into primitives with the gesture grammar. Everything is
// in the camera frame of the (static) robot.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"
#include "demoseg/hri/dwell.hpp"
#include "demoseg/hri/gesture.hpp"
#include "demoseg/hri/spot_detector.hpp"
#include "demoseg/hri/spot_point.hpp"
#include "demoseg/hri/tracker.hpp"
#include "demoseg/hri/wall.hpp"

namespace demoseg::hri {

struct DesignatorParams {
  SpotParams spot;
  SpotPointParams point;
  TrackerParams tracker;
  DwellParams dwell;
  GestureParams gesture;
  DepthWallParams wall;
  void validate() const;
};

struct DesignationFrame {
  int index = 0;
  double time_s = 0;
  TrackedSpot spot;
  std::optional<Waypoint> waypoint;         ///< formed in this frame
  std::vector<SequenceResult> sequences;    ///< ended in this frame
};

class Designator {
 public:
  /// `on_waypoint` is called once per way-point (e.g. to play the acknowledgement).
  explicit Designator(const CameraIntrinsics& camera, const DesignatorParams& params = {},
                      std::function<void(const Waypoint&)> on_waypoint = {});
  DesignationFrame process(int index, double t_s, const RgbImage& rgb, const DepthImage& depth);
  /// Ends the open sequence at the end of the data.
  std::vector<SequenceResult> finish();

  const std::vector<Waypoint>& waypoints() const { return waypoints_; }
  const std::vector<SequenceResult>& sequences() const { return sequences_; }

 private:
  CameraIntrinsics camera_;
  DesignatorParams params_;
  std::function<void(const Waypoint&)> on_waypoint_;
  SpotTracker tracker_;
  DwellDetector dwell_;
  GestureGrammar grammar_;
  std::vector<Waypoint> waypoints_;
  std::vector<SequenceResult> sequences_;
  DepthImage wall_depth_;  ///< the latest depth frame, for finish()
  double last_t_ = 0;
};

}  // namespace demoseg::hri
