#pragma once
// A frame prepared once for every stage that needs it (registration, classification, obstacle fitting):
// the organized points, a coarser pyramid level with normals for projective association, and a voxel
// sample for ICP. Plain Eigen arrays, so the kernels know nothing of PCL point types.
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include "demoseg/core/types.hpp"

namespace demoseg {

struct ScanView {
  std::uint64_t id = 0;        ///< unique per prepared frame (lets aligners cache per-frame features)
  CameraIntrinsics camera;     ///< pinhole model of the organized grid
  std::vector<Eigen::Vector3f> points;  ///< width*height, row-major, NaN where there is no reading
  std::size_t valid_count = 0;

  int level_scale = 2;                       ///< pixels of the full grid per pixel of the level
  int level_width = 0, level_height = 0;
  std::vector<Eigen::Vector3f> level_points;   ///< NaN where invalid
  std::vector<Eigen::Vector3f> level_normals;  ///< unit, toward the camera; NaN where not estimable; empty
                                               ///< until computed (see ScanParams::compute_normals)

  std::vector<Eigen::Vector3f> samples;   ///< voxel-grid centroids (fewer than the sample budget)
  /// Valid level points on a regular pixel grid (ScanParams::icp_source_step): readings on the surface,
  /// which projective ICP uses to correct the directions the wall itself fixes (see ProjectiveIcp). Empty
  /// for a view built by hand; the ICP then skips that correction.
  std::vector<Eigen::Vector3f> icp_points;
  double sample_leaf_m = 0.0;             ///< leaf size that met the budget

  Pose odometry = Pose::Identity();
  double timestamp = 0.0;

  bool hasNormals() const { return !level_normals.empty(); }
  int width() const { return camera.width; }
  int height() const { return camera.height; }
  static bool valid(const Eigen::Vector3f& p) { return std::isfinite(p.z()); }
  static Eigen::Vector3f nanPoint() {
    const float n = std::numeric_limits<float>::quiet_NaN();
    return Eigen::Vector3f(n, n, n);
  }
};

}  // namespace demoseg
