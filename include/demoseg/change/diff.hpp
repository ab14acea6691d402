#pragma once
// Change detection between a pre-move and a post-move frame (paper Sect. 4.6, Figs. 5-6; docs/change.md).
//
// Superficial diff: leaves of the two binary occupancy octrees (a voxel grid of `voxel_m` leaves) are compared;
// a voxel occupied before counts as demolished only if the after frame *sees through it* (its ray reaches a
// surface behind it), because a Kinect frame is a 2.5D surface and a voxel with no reading after is unobserved,
// not removed. Regions are 26-connected clusters of demolished voxels above a minimum size; their area is the
// before surface's demolished fraction per leaf cell, projected onto the wall plane.
// Volumetric diff: the XOR of the two octrees, restricted to the demolished regions, gives the points of the
// removed (front) and new (back) surfaces that enclose the excavated volume; its convex hull, its 3D alpha
// shape and a 2.5D height difference on the segmentation plane give three volume estimates.
//
// Templated entry points are declared here and defined in impl/diff.hpp; they are explicitly instantiated for
// pcl::PointXYZ and pcl::PointXYZRGB in the library.
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <pcl/point_cloud.h>

#include "demoseg/core/types.hpp"

namespace demoseg::change {

/// Which hull volumes the volumetric diff computes (the 2.5D volume is always computed: it is cheap).
enum class HullMode { None, Convex, Concave, Both };
/// Parses "none|convex|concave|both"; throws ParameterError naming `where` otherwise.
HullMode parseHullMode(const std::string& text, const std::string& where);
const char* toString(HullMode mode);

/// Parameters of the diff. Defaults are for a Kinect v1 at 0.5-2 m from the wall.
struct DiffParams {
  double voxel_m = 0.01;          ///< octree leaf edge; also the area cell on the wall plane. > 0
  int min_region_voxels = 4;      ///< smaller 26-connected clusters are sensor noise (4 cm^2 at 1 cm). >= 2
  /// Kinect v1 axial noise sigma(z) = noise_coeff_per_m * z^2 (Khoshelham & Elberink 2012; z and sigma in m).
  double noise_coeff_per_m = 1.425e-3;
  /// A surface moved if its depth along a ray changed by more than max(0.5 voxel_m, noise_sigmas*sqrt(2)*sigma(z))
  /// (sqrt(2): both frames are noisy). 3 sigmas leave 0.13 % of unchanged points as candidates, which the
  /// voxel majority vote and the region size filter then remove.
  double noise_sigmas = 3.0;
  /// A new surface farther than this behind the wall plane is background seen through a hole, not the back of
  /// an excavation, and is left out of the volumes (the hole still counts as demolished area). > 0
  double max_depth_m = 0.3;
  /// Offset of the structured-light projector from the depth camera along the camera's x axis (Kinect v1:
  /// +7.5 cm). A removed surface reveals the background far behind it, whose projector rays are then partly
  /// blocked by the hole's rim: a shadow band of f*b*(1/z_wall - 1/z_back) px (33 px of a 48 px brick at
  /// 0.85 m) gets no reading. A before point whose after pixel has no reading although the projector would
  /// have lit it (its projector ray is clear in the after frame) is therefore evidence of removal; such
  /// points extend regions that seen-through points started (never start one). 0 disables the inference.
  double projector_baseline_m = 0.075;
  /// Probability that the sensor loses a pixel next to a depth edge (the dark rims of Kinect v1 depth
  /// images; 0.7 on each side of an edge). Weighs the pixels without a reading along a region's rim: in a
  /// run of them between an intact reading and the hole, the intact side's edge pixel is one of them with
  /// this probability (docs/change.md). [0, 1)
  double edge_dropout = 0.7;
  /// Longest run of 2.5D cells that neither frame sees (behind an obstacle: the paper's tubes are 2-4 cm
  /// across, plus their projector shadow and parallax) that is interpolated between region cells. >= 0
  double max_fill_gap_m = 0.06;
  double cell_25d_m = 0.005;      ///< raster cell of the 2.5D volume on the plane (5 mm: see docs/change.md). > 0
  /// Re-levelling (docs/change.md): before differencing, the after heights of each region are corrected by a
  /// plane (offset and tilt) fitted to the height differences on a ring of intact wall around it, which must
  /// be zero. That cancels the relative registration error along the wall normal (the propagator's poses are
  /// off by up to ~1.5 mm along the view between frames, ~10 % of a 1 cm deep dig's volume).
  bool relevel = true;
  /// Fewest unchanged ring cells (cell_25d_m, both frames read them, every before point there confirmed by
  /// the after surface) a region's re-levelling needs; with fewer it is not re-levelled
  /// (Region::relevel = TooSmall). With enough cells on one side only, only the offset is fitted. >= 3
  int min_relevel_cells = 40;
  /// Width of that ring in 2.5D cells, outside the farthest the sub-threshold margin may grow. >= 1
  int relevel_ring_cells = 6;
  /// Occlusion completion (only when the wall's courses are given to ChangeDetector::run, organized scans):
  /// the wall is cut into vertical strips this wide within each course; a strip whose visible face is at
  /// least `completion_min_visible` of its course area lends its demolished fraction to the part of it that
  /// a foreground obstacle hides from the before view (docs/change.md). Narrower than any joint spacing, so
  /// a strip is one unit of the course or straddles one joint. > 0
  double completion_strip_m = 0.005;
  /// (0, 1]: below it a strip is too little seen for its fraction to stand for the hidden rest.
  double completion_min_visible = 0.25;
  HullMode hull = HullMode::Both;
  /// Alpha (squared radius, m^2) of the concave hull; empty = automatic per region (docs/change.md). > 0
  std::optional<double> alpha_m2;
  /// Hulls of regions with more points than this use a deterministic spatial subsample (speed bound). >= 100
  std::size_t max_hull_points = 20000;
  /// The same for the alpha shape, whose Delaunay triangulation and cell sort cost ~5 us per point here
  /// against ~1 us for the convex hull. >= 100
  std::size_t max_alpha_points = 3000;

  /// Throws ParameterError naming `where` if a value is out of its domain.
  void validate(const std::string& where) const;
};

/// How a region's after heights were re-levelled against the intact wall around it (DiffParams::relevel).
enum class Relevel {
  Off,       ///< disabled by DiffParams::relevel
  Plane,     ///< offset and tilt fitted on a ring that surrounds the region
  Offset,    ///< offset only: the ring covers too few directions around the region to fix a tilt
  TooSmall,  ///< fewer than DiffParams::min_relevel_cells unchanged ring cells: not re-levelled
  Rejected   ///< the fitted correction exceeded the see-through tolerance (the ring is not intact): not applied
};
const char* toString(Relevel r);

/// One demolished region (a cluster of demolished voxels).
struct Region {
  double area_m2 = 0.0;                               ///< demolished area projected on the wall plane
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero(); ///< area-weighted centroid of the removed surface (before frame)
  std::size_t removed_voxels = 0;                     ///< leaves occupied before and seen through after
  std::size_t new_voxels = 0;                         ///< leaves of the newly exposed surface behind it
  std::size_t hull_points = 0;                        ///< XOR points the hulls were computed from
  double volume_convex_m3 = 0.0;
  double volume_concave_m3 = 0.0;
  double volume_25d_m3 = 0.0;
  double alpha_m2 = 0.0;                              ///< alpha used for the concave hull (0 if not computed)
  double max_depth_m = 0.0;                           ///< deepest 2.5D cell of the region (m, along the normal)
  Relevel relevel = Relevel::Off;                     ///< how its after heights were re-levelled
  std::size_t relevel_cells = 0;                      ///< unchanged ring cells the re-levelling used (inliers)
  /// The correction added to the after heights along the normal at the region's centroid (m; positive:
  /// the after surface was registered too deep), and its slope across the plane (m per m, magnitude).
  double relevel_offset_m = 0.0;
  double relevel_tilt = 0.0;
  double relevel_rms_m = 0.0;                         ///< RMS of the ring's residuals after the fit (m)
  /// Of area_m2, the part inferred behind foreground obstacles from the courses (occlusion completion;
  /// 0 without courses): the before view never saw it.
  double occlusion_fill_m2 = 0.0;
};

/// A wall-plane cell (voxel_m x voxel_m, in the plane basis of `PlaneBasis`) with its demolished fraction;
/// used for progress and for the front-view map.
struct DemolishedCell {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< on the plane, before frame
  double fraction = 0.0;                             ///< 0..1 of the cell's observed before surface
  int region = 0;                                    ///< index into DiffResult::regions
};

struct DiffResult {
  enum class Status { Ok, NoChange };
  Status status = Status::NoChange;
  double area_m2 = 0.0;
  /// The part of area_m2 whose before surface lay on the wall plane (within the diff's tolerance): the
  /// initial face this step took. A surface already behind the face (an excavation deepened, a brick an
  /// earlier push moved back) left the face in an earlier step and is not in it. Organized scans only
  /// (pixel footprints); -1 for unorganized ones.
  double face_area_m2 = -1.0;
  /// Of area_m2 (and face_area_m2), the part inferred behind foreground obstacles (Region::occlusion_fill_m2).
  double occlusion_fill_m2 = 0.0;
  /// With courses: how far the course lines lie above the given ones (m), measured on the regions' visible
  /// horizontal edges; empty when too few edges agree, and then nothing is completed.
  std::optional<double> course_phase_m;
  std::vector<Region> regions;
  double volume_convex_m3 = 0.0;   ///< sums over regions (0 when the hull mode skips it)
  double volume_concave_m3 = 0.0;
  double volume_25d_m3 = 0.0;
  std::size_t changed_voxels = 0;  ///< XOR voxels kept after filtering (removed + new)
  std::vector<DemolishedCell> cells;
  std::vector<Eigen::Vector3f> xor_points;  ///< removed and new surface points of all regions, before frame
  /// The XOR's leaves, as integer leaf indices floor(p / voxel_m) in the before frame: the leaf grid of an
  /// octomap::OcTree of resolution voxel_m (its OcTreeKey minus tree_max_val, 32768). Removed: occupied before,
  /// seen through and unoccupied after, in a region (the rim leaves, still occupied after, are not); new:
  /// occupied after behind a region, unoccupied before. tests/change/test_octomap_reference.cpp checks
  /// them against OctoMap's trees of the same frames.
  std::vector<Eigen::Vector3i> removed_leaves, new_leaves;
  // What the diff saw, for judging how far to trust it.
  std::size_t before_points = 0, after_points = 0;  ///< finite points
  std::size_t seen_through = 0;   ///< before points the after frame sees through (candidates, before filtering)
  std::size_t unobserved = 0;     ///< before points the after frame cannot judge (no reading, occluded, outside)
  /// Of those, points with no after reading where the projector would have lit them (the weight of such
  /// points that counted as removed, 0.5 for ambiguous rim pixels; see DiffParams::projector_baseline_m).
  double shadow_inferred = 0.0;
  double time_ms = 0.0;
  std::map<std::string, double> stages_ms;
};
const char* toString(DiffResult::Status s);

/// A masonry wall's horizontal courses, in the diff's common (before) frame: every unit spans its course's
/// height, so a unit that is gone over the visible part of its height is gone over the hidden part too.
/// That lets the diff complete a region behind a tube that hides part of a brick from the camera (a
/// horizontal conduit over a course, a vertical one's end), where no view from the robot's camera height sees.
struct Courses {
  Eigen::Vector3d up = Eigen::Vector3d::Zero();  ///< up along the wall (projected onto its plane by the diff)
  double foot = 0.0;                             ///< up . p of the bottom of the lowest course (m)
  double height_m = 0.0;                         ///< course height (m), > 0
};

/// A frame's points in its own sensor frame (NaN = no reading) with the sensor's pose in the common frame.
/// Organized scans (width*height == points.size(), height > 1) are treated as depth images; others are
/// rasterized into a z-buffer.
struct Scan {
  std::vector<Eigen::Vector3f> points;
  int width = 0;
  int height = 0;
  Pose T_common_sensor = Pose::Identity();
};

/// Converts a PCL cloud. The sensor pose in the cloud's frame is its sensor_origin_/sensor_orientation_
/// (identity for camera-frame clouds such as the dataset reader's); T_common_cloud maps the cloud's frame into
/// the common frame. Throws DataError (naming `where`) if the cloud is null or has no finite point.
template <typename PointT>
Scan toScan(const typename pcl::PointCloud<PointT>::ConstPtr& cloud, const Pose& T_common_cloud,
            const std::string& where);

/// The two frames, in before's frame: T_before_after maps after's points into before's frame (identity when
/// the clouds are already aligned); `plane` is the segmentation plane in before's frame.
template <typename PointT>
struct DiffInput {
  typename pcl::PointCloud<PointT>::ConstPtr before;
  typename pcl::PointCloud<PointT>::ConstPtr after;
  Pose T_before_after = Pose::Identity();
  Plane plane;
};

class ChangeDetector {
 public:
  /// Throws ParameterError if `params` is invalid.
  explicit ChangeDetector(DiffParams params = {});
  const DiffParams& params() const { return params_; }

  /// `courses` (in before's frame): see the Scan overload.
  template <typename PointT>
  DiffResult run(const DiffInput<PointT>& input, const std::optional<Courses>& courses = std::nullopt) const;
  /// The same on scans already in one common (before) frame. With `courses`, regions are completed behind
  /// foreground obstacles (DiffParams::completion_strip_m); throws ParameterError if they are degenerate.
  DiffResult run(const Scan& before, const Scan& after, const Plane& plane,
                 const std::optional<Courses>& courses = std::nullopt) const;

 private:
  DiffParams params_;
};

/// An orthonormal basis of a plane for rasters and front views: e1 along the camera's x axis projected on the
/// plane (image right), e2 = e1 x normal (image down), origin the foot of the perpendicular from the camera.
struct PlaneBasis {
  Eigen::Vector3d origin, e1, e2, normal;
  explicit PlaneBasis(const Plane& plane);
  Eigen::Vector2d coords(const Eigen::Vector3d& p) const { return {(p - origin).dot(e1), (p - origin).dot(e2)}; }
  Eigen::Vector3d point(double s, double t) const { return origin + s * e1 + t * e2; }
};

}  // namespace demoseg::change
