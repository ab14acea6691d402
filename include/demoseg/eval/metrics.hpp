#pragma once
// The paper's evaluation measures (Sect. 6.3, Table 1), each computable against the simulator's exact
// ground truth or against the paper's own (RANSAC planar matching run on each frame).
#include <optional>
#include <vector>

#include "demoseg/core/image.hpp"
#include "demoseg/core/scan.hpp"
#include "demoseg/core/types.hpp"
#include "demoseg/segmentation/obstacles.hpp"

namespace demoseg::eval {

struct PlaneDisplacement {
  double angle_deg = 0.0;  ///< between the normals
  double offset_m = 0.0;   ///< distance between the planes, measured at the wall's centre
};
/// `centre` is a point on the true wall (e.g. the centroid of its ground-truth pixels).
PlaneDisplacement planeDisplacement(const Plane& estimate, const Plane& truth, const Eigen::Vector3d& centre);

struct SegmentationIndex {
  std::size_t evaluated = 0;  ///< ground-truth wall and obstacle pixels with a reading
  std::size_t wrong = 0;      ///< ... whose estimated label differs
  double percent() const { return evaluated ? 100.0 * static_cast<double>(wrong) / evaluated : 0.0; }
};
/// The % of ground-truth wall and obstacle points that are misclassified (paper Sect. 6.3).
SegmentationIndex segmentationIndex(const LabelImage& estimate, const LabelImage& truth);

struct PoseError {
  double translation_m = 0.0;
  double rotation_deg = 0.0;
};
PoseError poseError(const Pose& estimate, const Pose& truth);

/// Centroid of the ground-truth wall pixels (NaN-free), projected on `truth_plane`; nullopt if none.
std::optional<Eigen::Vector3d> wallCentre(const ScanView& view, const LabelImage& truth, const Plane& truth_plane);

struct ObstacleCheckParams {
  std::size_t min_visible_points = 200;  ///< paper: an obstacle counts when at least this many points see it
  double axis_tolerance_m = 0.01;
  double angle_tolerance_deg = 10.0;
  double radius_tolerance_m = 0.005;
  double surface_band_m = 0.01;          ///< ground-truth obstacle pixels are assigned to the nearest tube
};

struct ObstacleCheck {
  std::vector<std::size_t> visible_points;  ///< per ground-truth cylinder
  int missed = 0;    ///< visible cylinders with no matching primitive
  int spurious = 0;  ///< primitives that match no ground-truth obstacle
  bool error() const { return missed > 0 || spurious > 0; }
};
/// `truth` in the same camera frame as `estimate`; `labels` is the ground-truth label image of `view`.
ObstacleCheck checkObstacles(const std::vector<Obstacle>& estimate, const std::vector<Cylinder>& truth,
                             const ScanView& view, const LabelImage& labels, const ObstacleCheckParams& p = {});

/// Whether a fitted cylinder matches a true one: axis within tolerance at the fit's midpoint, angle, radius.
bool cylinderMatches(const Cylinder& fit, const Cylinder& truth, const ObstacleCheckParams& p);

}  // namespace demoseg::eval
