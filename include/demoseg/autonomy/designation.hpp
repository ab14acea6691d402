#pragma once
// The designation episode before a demolition (issue 8, items 4-5; docs/hri.md, "In the closed loop"): the
// supervisor's dwells, as the robot's camera sees them from the survey pose, go through demoseg::hri, and the
// primitives it forms become the loop's designated constraints (autonomy::Designated) next to the obstacles
// the loop finds itself. The robot stands at the survey pose throughout, so the designation's camera frame is
// the loop's model frame.
#include <functional>
#include <string>
#include <vector>

#include "demoseg/autonomy/demolition.hpp"
#include "demoseg/hri/designator.hpp"
#include "demoseg/sim/designation.hpp"

namespace demoseg::autonomy {

struct DesignationRun {
  std::vector<hri::Waypoint> waypoints;        ///< camera frame of the survey (the loop's model frame)
  std::vector<hri::SequenceResult> sequences;  ///< every sequence with its status, rejected ones too
  Designated designated;                       ///< the primitives, for DemolitionLoop::addDesignated
  int frames = 0, spot_frames = 0;             ///< frames processed; frames whose spot got a 3D point
  double cpu_ms = 0;                           ///< demoseg::hri over all frames (thread CPU)
  /// Ground truth (the episode's): per designated tube, in the order of `sequences`, the farthest point of its
  /// axis from the nearest true walled-in tube's axis.
  std::vector<double> tube_axis_error_m;
  int true_tubes = 0;                          ///< walled-in tubes the supervisor designated
};

/// The loop's constraints from hri's primitives (the same frame): tubes as capsules, no-go polygons, the
/// way-points of the sequences that made a primitive, and every sequence that made none (status: message).
Designated toDesignated(const std::vector<hri::SequenceResult>& sequences);

/// Runs demoseg::hri over every frame of `episode` and fills the truth figures from the episode.
DesignationRun runDesignation(const sim::DesignationEpisode& episode, const hri::DesignatorParams& params = {},
                              const std::function<void(const hri::Waypoint&)>& on_waypoint = {});

/// Farthest distance of the designated tube's axis (its vertices and every 5 % of each segment) from the
/// nearest true walled-in tube's axis, both in the episode's camera frame.
double tubeAxisError(const hri::DesignatedPrimitive& tube, const sim::DesignationEpisode& episode);

}  // namespace demoseg::autonomy
