#pragma once
// The gesture grammar (paper Sect. 5, Fig. 7; docs/hri.md): way-points come in sequences, and a sequence
// becomes a primitive.
//
//   sequence  := waypoint+ , ended by the pointer being off for `sequence_gap_s` (or the end of the data),
//                or by a way-point within `close_radius_m` of the sequence's first one
//   open      -> a walled-in tube: a capsule chain through the way-points pushed `tube_depth_m` behind the
//                wall's surface, radius `tube_radius_m`
//   closed    -> a no-go region: the polygon of the way-points (the closing one dropped) on the wall plane
//
// Nothing is silent: a sequence of one way-point, a closed one with fewer than 3 distinct corners, way-points
// that are not on one plane, or a primitive that leaves the wall each end with a status and no primitive.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "demoseg/core/types.hpp"
#include "demoseg/hri/dwell.hpp"
#include "demoseg/hri/wall.hpp"
#include "demoseg/robot/collision.hpp"

namespace demoseg::hri {

struct GestureParams {
  double sequence_gap_s = 1.5;   ///< pointer off this long ends a sequence (shorter: a blink, a dropout)
  double close_radius_m = 0.03;  ///< a way-point this near the first one closes the sequence (2 R)
  double tube_radius_m = 0.015;  ///< designated tubes' radius (a 3/4" pipe, conservative)
  double tube_depth_m = 0.02;    ///< their axis behind the wall's surface
  double min_edge_m = 0.02;      ///< way-points closer than this to the previous one are one corner
  double wall_sample_m = 0.005;  ///< spacing of the on-wall checks along the primitive's edges
  void validate() const;
};

enum class PrimitiveKind { WalledInTube, NoGoRegion };
const char* toString(PrimitiveKind k);

struct DesignatedPrimitive {
  PrimitiveKind kind = PrimitiveKind::WalledInTube;
  Plane plane;                          ///< the wall's plane (camera frame, normal toward the camera)
  std::vector<Eigen::Vector3d> points;  ///< tube: axis vertices (behind the wall); no-go: polygon corners (on it)
  double radius_m = 0;                  ///< tube radius (0 for a no-go region)
  double depth_m = 0;                   ///< tube axis depth behind the surface
  std::vector<int> waypoints;           ///< indices of the way-points it came from
  /// The tube as capsules (one per segment), for the collision model (robot/collision.hpp). Empty for a
  /// no-go region.
  std::vector<robot::Capsule> capsules() const;
  /// Whether a point's projection onto the wall plane lies inside the no-go polygon.
  bool containsOnWall(const Eigen::Vector3d& p) const;
};

enum class SequenceStatus { Tube, NoGo, SingleWaypoint, DegeneratePolygon, NotPlanar, OutsideWall };
const char* toString(SequenceStatus s);

struct SequenceResult {
  SequenceStatus status = SequenceStatus::SingleWaypoint;
  std::string message;               ///< what happened, for the operator
  std::vector<Waypoint> waypoints;
  std::optional<DesignatedPrimitive> primitive;  ///< only for Tube and NoGo
  double time_s = 0;                 ///< when the sequence ended
};

class GestureGrammar {
 public:
  explicit GestureGrammar(const GestureParams& params = {});
  /// A new way-point; returns the sequence's result if it closed it.
  std::optional<SequenceResult> addWaypoint(const Waypoint& w, const WallSupport& wall);
  /// Called every frame: whether a spot was seen. Ends an open sequence after `sequence_gap_s` without one.
  std::optional<SequenceResult> tick(double t_s, bool spot_seen, const WallSupport& wall);
  /// Ends the open sequence, if any (end of the data).
  std::optional<SequenceResult> finish(double t_s, const WallSupport& wall);
  const std::vector<Waypoint>& pending() const { return pending_; }

 private:
  SequenceResult conclude(bool closed, double t_s, const WallSupport& wall);
  GestureParams params_;
  std::vector<Waypoint> pending_;
  double last_seen_s_ = 0;
};

}  // namespace demoseg::hri
