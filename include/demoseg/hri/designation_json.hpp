#pragma once
// Way-points and designated primitives as JSON, the contract of `demoseg designate --json` (DESIGN.md,
// docs/hri.md), shared by the tool and demoseg_node's demoseg/designation topic. nlohmann-json stays inside
// the library.
#include <string>

#include "demoseg/hri/dwell.hpp"
#include "demoseg/hri/gesture.hpp"

namespace demoseg::hri {

/// {"index", "point", "time", "dwell_start", "frame", "samples"}.
std::string waypointToJson(const Waypoint& w);
/// {"type": "capsule_chain" | "polygon", "kind", "plane", "waypoints", then "axis", "radius", "depth" (tube) or
/// "vertices" (no-go region)}.
std::string primitiveToJson(const DesignatedPrimitive& p);

}  // namespace demoseg::hri
