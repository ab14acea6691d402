#pragma once
// The per-frame JSON of the tool's contract (DESIGN.md, "The tool's JSON"), shared by `demoseg segment`,
// the benchmark and the ROS node's status topic. nlohmann-json stays inside the library.
#include <string>

#include "demoseg/segmentation/propagator.hpp"

namespace demoseg {

/// One element of "frames": index, status, plane (this frame's camera), obstacles, pose (camera k -> 0, TUM
/// order), time_ms, stages_ms, fitness, plus diagnostics (message, inlier/overlap fractions, matched_obstacles).
std::string frameToJson(const FrameResult& r, int indent = -1);
/// The obstacle list alone: [{"type":"cylinder","point","direction","radius","length"} | {"type":"box",...}].
std::string obstaclesToJson(const std::vector<Obstacle>& obstacles, int indent = -1);

}  // namespace demoseg
