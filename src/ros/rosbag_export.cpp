#include "demoseg/ros/rosbag_export.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>

#include <pcl/point_types.h>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_msgs/TFMessage.h>

#include "demoseg/core/error.hpp"
#include "demoseg/ros/depth_cloud.hpp"
#include "demoseg/ros/frame_processor.hpp"

namespace demoseg::ros1 {
namespace {

template <typename PointT>
sensor_msgs::PointCloud2 toCloud(const pcl::PointCloud<PointT>& pc, bool with_rgb) {
  sensor_msgs::PointCloud2 m = organizedCloud(static_cast<int>(pc.width), static_cast<int>(pc.height), with_rgb);
  m.is_dense = pc.is_dense;
  sensor_msgs::PointCloud2Iterator<float> x(m, "x"), y(m, "y"), z(m, "z");
  for (std::size_t i = 0; i < pc.size(); ++i, ++x, ++y, ++z) {
    *x = pc[i].x;
    *y = pc[i].y;
    *z = pc[i].z;
    if constexpr (std::is_same_v<PointT, pcl::PointXYZRGB>) {
      if (with_rgb) {  // the openni convention: 0x00RRGGBB stored in the bytes of a float
        const std::uint32_t rgb = (std::uint32_t(pc[i].r) << 16) | (std::uint32_t(pc[i].g) << 8) | pc[i].b;
        std::memcpy(&m.data[i * m.point_step + 12], &rgb, 4);
      }
    }
  }
  return m;
}

}  // namespace

RosbagExportResult exportRosbag(const io::Dataset& ds, const std::string& path, const RosbagExportOptions& o) {
  rosbag::compression::CompressionType compression = rosbag::compression::Uncompressed;
  if (o.compression == "lz4") compression = rosbag::compression::LZ4;
  else if (o.compression == "bz2") compression = rosbag::compression::BZ2;
  else if (o.compression != "none")
    throw ParameterError("--compression '" + o.compression + "': expected none, lz4 or bz2");
  if (o.first >= ds.size())
    throw ParameterError("--first " + std::to_string(o.first) + ": the dataset has " + std::to_string(ds.size()) +
                         " frames");
  for (const auto* name : {&o.cloud_topic, &o.camera_info_topic, &o.camera_frame, &o.odom_frame})
    if (name->empty()) throw ParameterError("export-rosbag: topic and frame names must not be empty");
  const std::size_t n = o.frames ? std::min(o.frames, ds.size() - o.first) : ds.size() - o.first;
  const bool rgb = o.rgb && ds.hasRgb();

  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    throw OutputError(path + ": cannot create the bag (" + e.what() + ")");
  }
  bag.setCompression(compression);
  RosbagExportResult result;
  try {
    auto info = cameraInfo(ds.camera());
    info.header.frame_id = o.camera_frame;
    for (std::size_t k = o.first; k < o.first + n; ++k) {
      // tf reads a zero stamp as "the latest transform", and rosbag refuses it.
      if (!(ds.timestamp(k) > 1e-6))
        throw DataError(ds.folder() + ": frame " + std::to_string(k) + " has time " + std::to_string(ds.timestamp(k)) +
                        " s; a ROS bag needs times after 0 (1 us, see below)");
      const ::ros::Time t(ds.timestamp(k));
      // rosbag orders messages of equal receipt time by connection, not by writing order: receiving tf and
      // CameraInfo 1 us before the cloud (their stamps stay the cloud's) makes every player deliver them first.
      const ::ros::Time before = t - ::ros::Duration(1e-6);
      tf2_msgs::TFMessage tf;
      geometry_msgs::TransformStamped ts;
      ts.header.stamp = t;
      ts.header.frame_id = o.odom_frame;
      ts.child_frame_id = o.camera_frame;
      ts.transform = toTransform(ds.odometry(k));
      tf.transforms.push_back(ts);
      bag.write("/tf", before, tf);
      info.header.stamp = t;
      info.header.seq = static_cast<std::uint32_t>(k - o.first);
      bag.write(o.camera_info_topic, before, info);
      sensor_msgs::PointCloud2 cloud = rgb ? toCloud(*ds.frame<pcl::PointXYZRGB>(k).cloud, true)
                                           : toCloud(*ds.frame<pcl::PointXYZ>(k).cloud, false);
      cloud.header = info.header;
      bag.write(o.cloud_topic, t, cloud);
      ++result.frames;
    }
    bag.close();
  } catch (...) {
    // A half-written bag would replay as a shorter sequence: remove it.
    try { bag.close(); } catch (...) {}
    std::error_code ec;
    std::filesystem::remove(path, ec);
    try {
      throw;
    } catch (const rosbag::BagException& e) {
      throw OutputError(path + ": writing the bag failed (" + e.what() + ")");
    }
  }
  std::error_code ec;
  result.bytes = static_cast<std::size_t>(std::filesystem::file_size(path, ec));
  return result;
}

}  // namespace demoseg::ros1
