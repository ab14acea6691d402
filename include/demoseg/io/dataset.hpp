#pragma once
// The dataset folder of DESIGN.md (Contracts), read and written; a TUM RGB-D benchmark sequence is read
// through the same interface. See docs/dataset.md.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pcl/point_cloud.h>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"
#include "demoseg/io/trajectory.hpp"

namespace demoseg::io {

/// The ground truth of scene.json that the core understands. Everything else in the file (brick lists,
/// removed volumes, ...) stays available as `json`, the file's full text, for the modules that need it.
struct SceneTruth {
  std::optional<Plane> plane;          ///< true segmentation plane, world frame
  std::vector<Cylinder> cylinders;     ///< true cylindrical obstacles, world frame
  std::string json;                    ///< the whole scene.json
};

/// Everything known about one frame. Optional members are absent when the dataset has no such file.
template <typename PointT>
struct Frame {
  std::size_t index = 0;
  double timestamp = 0.0;                           ///< seconds
  typename pcl::PointCloud<PointT>::Ptr cloud;      ///< organized, NaN where there is no reading
  Pose odometry = Pose::Identity();                 ///< camera-to-world prior from odometry
  std::optional<Pose> true_pose;                    ///< camera-to-world ground truth
  std::optional<LabelImage> labels;                 ///< ground-truth labels (Label codes)
};

/// Read-only access to a dataset folder. Opening validates the whole folder layout up front (camera.json,
/// frame numbering, odometry and ground-truth line counts), so that a bad dataset fails before any work is
/// done; image files are then read lazily, frame by frame, and checked as they are read.
class Dataset {
 public:
  enum class Format { Demoseg, TumRgbd };

  /// Throws IoError naming the file (and line) and the problem.
  static Dataset open(const std::string& folder);

  Format format() const { return format_; }
  const std::string& folder() const { return folder_; }
  const CameraIntrinsics& camera() const { return camera_; }
  std::size_t size() const { return depth_files_.size(); }
  bool hasOdometry() const { return has_odometry_; }
  bool hasGroundTruth() const { return !truth_.empty(); }
  bool hasRgb() const { return !rgb_files_.empty(); }
  bool hasLabels() const { return !label_files_.empty(); }
  const std::optional<SceneTruth>& scene() const { return scene_; }

  double timestamp(std::size_t k) const;
  /// Odometry prior of frame k; identity when the dataset has none (a TUM sequence).
  Pose odometry(std::size_t k) const;
  std::optional<Pose> truePose(std::size_t k) const;

  DepthImage depth(std::size_t k) const;
  std::optional<RgbImage> rgb(std::size_t k) const;
  std::optional<LabelImage> labels(std::size_t k) const;

  /// Reads and back-projects frame k (explicitly instantiated for pcl::PointXYZ and pcl::PointXYZRGB).
  template <typename PointT>
  Frame<PointT> frame(std::size_t k) const;

  std::string depthPath(std::size_t k) const;

 private:
  void checkIndex(std::size_t k) const;

  Format format_ = Format::Demoseg;
  std::string folder_;
  CameraIntrinsics camera_;
  std::vector<double> timestamps_;
  std::vector<std::string> depth_files_, rgb_files_, label_files_;
  std::vector<Pose> odometry_;
  std::vector<Pose> truth_;
  bool has_odometry_ = false;
  std::optional<SceneTruth> scene_;
};

/// Reads camera.json; throws IoError naming the file for bad JSON, a missing field or a bad value.
CameraIntrinsics readCameraJson(const std::string& path);
std::string cameraToJson(const CameraIntrinsics& camera);
/// Parses the core's part of scene.json text; `where` names the file in errors.
SceneTruth parseSceneJson(const std::string& text, const std::string& where);

/// Writes a dataset folder frame by frame. Frames must come in order 0, 1, 2, ...; odometry.txt and
/// groundtruth.txt are written by finish() (also called by the destructor, which swallows errors).
class DatasetWriter {
 public:
  /// Creates `folder` and its sub-folders; throws IoError if it cannot.
  DatasetWriter(const std::string& folder, const CameraIntrinsics& camera);
  ~DatasetWriter();
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  void writeFrame(double timestamp, const DepthImage& depth, const Pose& odometry,
                  const RgbImage* rgb = nullptr, const LabelImage* labels = nullptr,
                  const Pose* true_pose = nullptr);
  /// scene.json's full text (the writer does not interpret it).
  void writeScene(const std::string& json_text);
  void finish();
  std::size_t framesWritten() const { return odometry_.size(); }

 private:
  std::string folder_;
  CameraIntrinsics camera_;
  std::vector<StampedPose> odometry_, truth_;
  bool finished_ = false;
};

/// "000042"
std::string frameName(std::size_t k);

}  // namespace demoseg::io
