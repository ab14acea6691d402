#pragma once
// Change detection over a dataset: where each frame's pose and wall plane come from, and the per-step
// progress of a whole sequence (what `demoseg diff DATASET:I DATASET:J` and `demoseg progress` run).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <pcl/point_types.h>

#include "demoseg/change/diff.hpp"
#include "demoseg/change/progress.hpp"
#include "demoseg/core/image.hpp"
#include "demoseg/io/dataset.hpp"

namespace demoseg::change {

/// Per-frame poses relative to frame 0 (camera k to camera 0) and, when known, the wall plane in each frame's
/// camera coordinates.
struct SequencePoses {
  std::vector<Pose> T_0_k;
  std::vector<std::optional<Plane>> plane_k;
  std::string source;  ///< "segment json FILE", "ground truth", "odometry"
};

/// Reads the JSON of `demoseg segment --json` (DESIGN.md, Contracts): frames[k].pose = [tx,ty,tz,qx,qy,qz,qw]
/// camera k to camera 0, frames[k].plane in frame k's camera. Frames are placed by their "index". Throws
/// IoError naming the file and the problem.
SequencePoses readSegmentPoses(const std::string& path);

/// Poses from the dataset: groundtruth.txt if present, otherwise odometry.txt; planes from scene.json's
/// true plane transformed into each camera, when scene.json has one.
SequencePoses datasetPoses(const io::Dataset& dataset);

/// Poses and planes estimated by the segmentation-plane propagator (`demoseg segment DATASET --variant V
/// --seed S --json` gives the same): what a robot has, where groundtruth.txt is the simulator's knowledge.
/// Lost frames keep the propagator's last pose. Throws what the propagator throws (a first frame without a
/// wall plane).
SequencePoses propagatedPoses(const io::Dataset& dataset, const std::string& variant = "odom-refined",
                              std::uint64_t seed = 42);

/// The simulator's removed volume between frames `before` and `after` (m^3, from scene.json's
/// steps[].cumulative_removed_volume_m3), when the dataset has one; nullopt otherwise.
std::optional<double> trueRemovedVolume(const io::Dataset& dataset, std::size_t before, std::size_t after);

/// The part of that volume on wall both frames image (scene.json's steps[].removed_volume_in_view_m3, which
/// the simulator writes for consecutive frames): the most any diff of the two frames can measure. Material
/// dug outside either camera's frustum is in trueRemovedVolume but in no point of either cloud. nullopt
/// when the dataset has no such record or the frames are not consecutive.
std::optional<double> trueRemovedVolumeInView(const io::Dataset& dataset, std::size_t before, std::size_t after);

/// A deterministic RANSAC plane (PCL, fixed seed) on the cloud, oriented toward its sensor; the fallback
/// when neither a segment JSON nor scene.json gives the plane. Throws DataError if none is found.
Plane fitWallPlane(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, double distance_m = 0.01);

struct SequenceStep {
  std::size_t before = 0, after = 0;
  DiffResult diff;
  StepProgress progress;
};

struct SequenceReport {
  std::string poses_source;
  double initial_wall_area_m2 = 0.0;
  std::vector<SequenceStep> steps;
  RgbImage front_view;
  double time_ms = 0.0;
};

/// Diffs every consecutive pair (k-1, k) and accumulates progress on frame 0's wall plane. `poses` and
/// `plane0` (frame 0's camera) come from the functions above. Throws DataError for a dataset of < 2 frames.
SequenceReport runSequence(const io::Dataset& dataset, const SequencePoses& poses, const Plane& plane0,
                           const DiffParams& params);

}  // namespace demoseg::change
