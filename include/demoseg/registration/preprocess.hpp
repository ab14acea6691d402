#pragma once
// Turns a PCL organized cloud into a ScanView: range gating, a pyramid level with integral-image normals,
// and a voxel-grid sample under a point budget (the paper's "fewer than 10k points", Sect. 4.2).
#include <vector>

#include <pcl/point_cloud.h>

#include "demoseg/core/image.hpp"
#include "demoseg/core/noise.hpp"
#include "demoseg/core/scan.hpp"

namespace demoseg {

struct ScanParams {
  double min_range_m = 0.4;        ///< Kinect v1 gives no valid depth nearer than ~0.5 m
  double max_range_m = 4.0;        ///< beyond ~4 m its noise (> 2 cm) makes points useless for registration
  int level_scale = 2;             ///< association / normal level: 320x240 for a 640x480 frame
  double normal_radius_m = 0.012;  ///< normal window half-width on the surface (~ the smallest tube radius)
  double max_curvature = 0.08;     ///< lambda0 / sum(lambda): above this the window straddles an edge
  std::size_t max_samples = 9000;  ///< voxel sample budget (paper: fewer than 10k points)
  double initial_leaf_m = 0.01;    ///< voxel leaves form the ladder initial_leaf * 1.25^k; the first under budget
  /// Projective ICP's surface readings: every n-th level pixel each way (~7.6k on a QVGA level). The ICP
  /// runs on the voxel samples, which weigh surfaces by area (the tubes' oblique flanks hold the slide along
  /// the wall), and then corrects the three best-observed directions (the wall's normal and its two tilts)
  /// on these readings: a voxel that straddles a crease (a tube's foot) has its centroid in mid-air, a few mm
  /// off both surfaces, and those centroids pulled the registration ~0.2 mm along the wall's normal.
  int icp_source_step = 3;
  /// Level normals are only needed where a frame serves as a registration target; a propagator that keeps
  /// one reference turns them off and calls ensureNormals() on the frames that become references.
  bool compute_normals = true;
  int threads = 1;                 ///< OpenMP threads for the per-pixel passes (1 = none spawned)
  DepthNoiseModel noise;
};

/// Builds a ScanView. `camera` describes the organized grid; when the cloud comes without intrinsics, use
/// estimateIntrinsics(). Throws ParameterError if the cloud is not organized as camera.width x height.
template <typename PointT>
ScanView prepareScan(const pcl::PointCloud<PointT>& cloud, const CameraIntrinsics& camera,
                     const ScanParams& params = {}, const Pose& odometry = Pose::Identity(), double timestamp = 0.0);

/// Builds a ScanView straight from a raw depth image (depth / camera.depth_scale = metres along z): the
/// back-projection and the preparation in one pass, without an intermediate PCL cloud. Throws
/// ParameterError if the image is not camera.width x camera.height x 1.
ScanView prepareScan(const DepthImage& depth, const CameraIntrinsics& camera, const ScanParams& params = {},
                     const Pose& odometry = Pose::Identity(), double timestamp = 0.0);
/// The same into an existing view, reusing its buffers (no allocation once warm: a frame-rate loop).
void prepareScanInto(ScanView& view, const DepthImage& depth, const CameraIntrinsics& camera,
                     const ScanParams& params = {}, const Pose& odometry = Pose::Identity(), double timestamp = 0.0);

/// Computes the level normals if the view has none yet (ScanParams::compute_normals was false).
void ensureNormals(ScanView& view, const ScanParams& params);

/// Recovers pinhole intrinsics from an organized cloud's own points (x/z = (u - cx)/fx, least squares).
/// Throws DataError if fewer than 100 valid points or the fit is inconsistent (not a pinhole grid).
template <typename PointT>
CameraIntrinsics estimateIntrinsics(const pcl::PointCloud<PointT>& cloud);

/// Fills level_*, normals and samples of a view whose `points` and `camera` are set.
void finalizeScan(ScanView& view, const ScanParams& params);

/// Voxel-grid centroids, in first-seen order (deterministic).
std::vector<Eigen::Vector3f> voxelCentroids(const std::vector<Eigen::Vector3f>& points, double leaf_m);

/// Projects a camera-frame point to pixel coordinates; false if behind the camera.
inline bool projectPoint(const CameraIntrinsics& c, const Eigen::Vector3f& p, float& u, float& v) {
  if (!(p.z() > 1e-6f)) return false;
  u = static_cast<float>(c.fx * p.x() / p.z() + c.cx);
  v = static_cast<float>(c.fy * p.y() / p.z() + c.cy);
  return true;
}

}  // namespace demoseg
