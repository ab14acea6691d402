#pragma once
// First-frame wall detection (paper Sect. 4.3): while the wall is still intact it is the plane the robot
// faces. Not simply the plane with most points: after voxel downsampling a room wall 1.5 m behind (or the
// floor) can outnumber the target wall. The robot points its sensor at its work (it approaches and aligns
// to the wall, paper Sect. 2.2), so among the candidates of sequential RANSAC the one that covers most of
// the central part of the image wins; planes seen nearly edge-on are never the target.
#include <cstdint>
#include <string>
#include <optional>
#include <vector>

#include "demoseg/core/noise.hpp"
#include "demoseg/core/scan.hpp"

namespace demoseg {

struct WallPlaneParams {
  double candidate_band_m = 0.01;   ///< RANSAC inlier band: brick-face unevenness (~5 mm) plus noise at 1-2 m
  double refine_k_sigma = 3.0;      ///< final inlier band, in sensor sigma at each point's depth
  double refine_floor_m = 0.003;    ///< ... but never tighter than the wall's own unevenness
  int iterations = 400;             ///< per candidate; 3-point samples, >99.9 % success at 30 % inliers
  int max_candidates = 5;
  /// Support in voxel samples. Kept low on purpose: the voxel budget spreads over the whole room, so the
  /// target wall may hold only a few hundred samples; image coverage (below) is what decides.
  double min_support_fraction = 0.02;
  std::size_t min_support_points = 150;
  double max_facing_angle_deg = 70.0;  ///< beyond this a plane is seen edge-on (a floor, a side wall)
  double central_window = 0.5;         ///< the central part of the image: this fraction of width and height
  double min_central_coverage = 0.2;   ///< of the central valid pixels, for the chosen wall
  std::uint64_t seed = 1;
};

/// 2-D coordinates on a plane: origin on the plane, e1 and e2 orthonormal in it.
struct PlaneFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX();
  Eigen::Vector3d e2 = Eigen::Vector3d::UnitY();
  Eigen::Vector2d to2d(const Eigen::Vector3d& p) const { return {e1.dot(p - origin), e2.dot(p - origin)}; }
  Eigen::Vector3d to3d(const Eigen::Vector2d& q) const { return origin + q.x() * e1 + q.y() * e2; }
  PlaneFrame transformed(const Pose& T) const;
};

/// The wall's extent: a convex polygon on the plane (counter-clockwise in frame coordinates).
struct WallRegion {
  PlaneFrame frame;
  std::vector<Eigen::Vector2d> polygon;
  bool contains(const Eigen::Vector2d& q, double margin_m = 0.0) const;  ///< margin > 0 grows the polygon
  double area() const;
  /// Grows the region by the convex hull of itself and `points` (3-D points on or near the plane).
  void grow(const std::vector<Eigen::Vector3d>& points);
  WallRegion transformed(const Pose& T) const;  ///< expressed in another frame (T maps old to new)
};

struct PlaneCandidate {
  Plane plane;
  std::size_t support = 0;
  double facing_angle_deg = 0.0;
  double distance_m = 0.0;
  double central_coverage = 0.0;  ///< fraction of the valid central pixels on this plane
  bool accepted = false;
  std::string reason;
};

struct WallPlaneResult {
  Plane plane;                   ///< oriented toward the camera
  WallRegion region;             ///< the inliers' extent
  std::size_t inliers = 0;       ///< voxel samples in the final band (they span the region)
  double rms_m = 0.0;            ///< of the final fit's inliers (level-image points in the noise band)
  std::vector<PlaneCandidate> candidates;
};

/// Throws DataError, listing what was found, when no candidate plane faces the camera with enough support.
WallPlaneResult detectWallPlane(const ScanView& view, const WallPlaneParams& params = {},
                                const DepthNoiseModel& noise = {});

/// Least-squares plane (PCA) through points, oriented toward the origin (the camera).
Plane fitPlanePca(const std::vector<Eigen::Vector3d>& points, double* rms = nullptr);

/// Re-fitting a predicted plane to the intact face it should lie on (refitFacePlane).
struct FaceRefitParams {
  /// The first band around the prediction: wider than the prediction's error (odometry drifts 1.5-2 cm
  /// over ten relocations), narrower than a brick's depth, so that holes and the background stay out.
  double search_band_m = 0.025;
  double min_band_m = 0.004;         ///< the final band is max(this, 3 sigma(z)) (the sensor's quantization)
  std::size_t min_points = 500;      ///< in the final band (of the points given)
  double max_angle_deg = 3.0;        ///< a larger correction is not this face: no refit
  double max_offset_m = 0.03;
};

/// A predicted plane (from a dead-reckoned pose, say) re-fitted by least squares to the points near it, in
/// shrinking bands (search band, a third of it, then the noise band): the intact face of an excavated wall
/// is still planar, and a pose off by millimetres along the normal moves every depth comparison against
/// it. Holes, the background and most of a tube lie outside the bands. The result keeps the prediction's
/// orientation. Points and plane are in the sensor frame (z is the depth that sets sigma). Empty when the final band has fewer than min_points or the correction exceeds the
/// limits. Invalid (non-finite) points are skipped.
std::optional<Plane> refitFacePlane(const std::vector<Eigen::Vector3f>& points, const Plane& predicted,
                                    const FaceRefitParams& params = {}, const DepthNoiseModel& noise = {});

/// Convex hull (Andrew's monotone chain), counter-clockwise.
std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> pts);

}  // namespace demoseg
