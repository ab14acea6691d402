#pragma once
// Obstacle-plane feedback (paper Sect. 4.5): tubes are fixed on the wall and never move, so the plane
// through their contact lines with the wall is an independent measurement of the wall plane, free of the
// error that registration accumulates frame after frame.
#include <optional>
#include <vector>

#include "demoseg/core/types.hpp"

namespace demoseg {

struct FeedbackParams {
  int min_obstacles = 2;              ///< K: cylinders that must be matched to the world model
  double min_spread_m = 0.05;         ///< contact lines must span a plane, not a line
  double max_angle_deg = 3.0;         ///< a feedback plane further than this from the propagated one is rejected
  double max_offset_m = 0.02;
  double match_axis_m = 0.02;         ///< matching a cylinder to a known one: axis distance, angle, radius
  double match_angle_deg = 10.0;
  double match_radius_m = 0.005;
};

/// The plane through the cylinders' contact lines with the wall behind them (`wall` gives the side: the
/// contact line is the axis moved by the radius away from the camera). Empty if fewer than 2 cylinders or
/// the lines do not span a plane.
std::optional<Plane> planeFromContactLines(const std::vector<Cylinder>& cylinders, const Plane& wall,
                                           double min_spread_m);

/// Whether two cylinders (in one frame) are the same tube, within the matching tolerances.
bool sameCylinder(const Cylinder& a, const Cylinder& b, const FeedbackParams& p);

/// Distance between the axis of `a` (at its midpoint) and the axis line of `b`.
double axisDistance(const Cylinder& a, const Cylinder& b);

}  // namespace demoseg
