// libFuzzer target: odometry.txt / groundtruth.txt (TUM trajectories) through readTumTrajectory.
#include <cmath>

#include "demoseg/core/error.hpp"
#include "demoseg/io/trajectory.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = demoseg::fuzz::inputFile("odometry.txt", data, size);
  try {
    for (const auto& p : demoseg::io::readTumTrajectory(path)) {
      // Every pose returned is a finite rigid transform.
      if (!std::isfinite(p.timestamp) || !p.pose.matrix().allFinite()) std::abort();
      const Eigen::Matrix3d r = p.pose.linear();
      if (!((r * r.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6)) std::abort();
    }
  } catch (const demoseg::Error&) {
  }
  return 0;
}
