#include "demoseg/hri/designator.hpp"

namespace demoseg::hri {

void DesignatorParams::validate() const {
  spot.validate();
  point.validate();
  tracker.validate();
  dwell.validate();
  gesture.validate();
  wall.validate();
}

Designator::Designator(const CameraIntrinsics& camera, const DesignatorParams& params,
                       std::function<void(const Waypoint&)> on_waypoint)
    : camera_(camera),
      params_(params),
      on_waypoint_(std::move(on_waypoint)),
      tracker_(params.tracker, params.point),
      dwell_(params.dwell),
      grammar_(params.gesture) {
  params_.validate();
}

DesignationFrame Designator::process(int index, double t, const RgbImage& rgb, const DepthImage& depth) {
  DesignationFrame f;
  f.index = index;
  f.time_s = t;
  last_t_ = t;
  const SpotDetection det = detectSpots(rgb, params_.spot);
  f.spot = tracker_.update(t, det, depth, camera_);
  std::optional<Eigen::Vector3d> p;
  if (f.spot.ok()) p = f.spot.point;
  const DepthWall wall(depth, camera_, params_.wall);
  if (auto w = dwell_.update(t, p, index)) {
    waypoints_.push_back(*w);
    f.waypoint = w;
    if (on_waypoint_) on_waypoint_(*w);
    if (auto s = grammar_.addWaypoint(*w, wall)) f.sequences.push_back(*s);
  }
  if (auto s = grammar_.tick(t, f.spot.seen(), wall)) f.sequences.push_back(*s);
  for (const auto& s : f.sequences) sequences_.push_back(s);
  wall_depth_ = depth;
  return f;
}

std::vector<SequenceResult> Designator::finish() {
  std::vector<SequenceResult> out;
  const DepthWall wall(wall_depth_, camera_, params_.wall);
  if (auto s = grammar_.finish(last_t_, wall)) {
    out.push_back(*s);
    sequences_.push_back(*s);
  }
  return out;
}

}  // namespace demoseg::hri
