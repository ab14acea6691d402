#pragma once
// A dataset folder as a ROS 1 bag (`demoseg export-rosbag DATASET --out FILE.bag`): what a Kinect on a
// youBot would have recorded, so that demoseg_node (and any ROS tool: rosbag play, rviz) can replay it.
// Part of demoseg::ros (DEMOSEG_WITH_ROS).
#include <cstddef>
#include <string>

#include "demoseg/io/dataset.hpp"

namespace demoseg::ros1 {

struct RosbagExportOptions {
  std::string cloud_topic = "camera/depth_registered/points";
  std::string camera_info_topic = "camera/depth_registered/camera_info";
  std::string camera_frame = "camera_depth_optical_frame";  ///< x right, y down, z forward (the library's)
  std::string odom_frame = "odom";
  bool rgb = true;                 ///< packed "rgb" field when the dataset has RGB images
  std::string compression = "lz4"; ///< none, lz4 or bz2
  std::size_t first = 0;
  std::size_t frames = 0;          ///< 0: all from `first`
};

struct RosbagExportResult {
  std::size_t frames = 0;
  std::size_t bytes = 0;
};

/// Writes, per frame at its timestamp: the tf odom -> camera from odometry.txt on /tf, the CameraInfo from
/// camera.json, then the organized cloud (x, y, z float32 packed with no padding, NaN where there is no
/// reading, plus rgb). Throws ParameterError for bad options, OutputError when the bag cannot be written.
RosbagExportResult exportRosbag(const io::Dataset& dataset, const std::string& path,
                                const RosbagExportOptions& options = {});

}  // namespace demoseg::ros1
