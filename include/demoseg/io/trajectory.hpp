#pragma once
// TUM trajectory files: one pose per line, "timestamp tx ty tz qx qy qz qw", '#' comments allowed.
#include <string>
#include <vector>

#include "demoseg/core/types.hpp"

namespace demoseg::io {

struct StampedPose {
  double timestamp = 0.0;  ///< seconds
  Pose pose = Pose::Identity();
};

/// Throws IoError "FILE:LINE: problem" for a malformed line, a non-finite value or a non-unit quaternion.
std::vector<StampedPose> readTumTrajectory(const std::string& path);
/// Fixed, locale-independent formatting (timestamps with 6 decimals, poses with 9), so equal input gives
/// byte-identical files.
void writeTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses);
std::string formatTumLine(const StampedPose& p);

}  // namespace demoseg::io
