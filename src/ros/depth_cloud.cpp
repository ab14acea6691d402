#include "demoseg/ros/depth_cloud.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include <sensor_msgs/point_cloud2_iterator.h>

#include "demoseg/core/error.hpp"
#include "demoseg/ros/frame_processor.hpp"

namespace demoseg::ros1 {

sensor_msgs::PointCloud2 organizedCloud(int width, int height, bool with_rgb) {
  sensor_msgs::PointCloud2 m;
  sensor_msgs::PointCloud2Modifier mod(m);
  if (with_rgb) {
    mod.setPointCloud2Fields(4, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32, "z",
                             1, sensor_msgs::PointField::FLOAT32, "rgb", 1, sensor_msgs::PointField::FLOAT32);
  } else {
    // Not setPointCloud2FieldsByString("xyz"): it pads points to 16 bytes.
    mod.setPointCloud2Fields(3, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32, "z",
                             1, sensor_msgs::PointField::FLOAT32);
  }
  mod.resize(static_cast<std::size_t>(width) * height);
  m.height = static_cast<std::uint32_t>(height);  // resize() makes one row
  m.width = static_cast<std::uint32_t>(width);
  m.row_step = m.point_step * m.width;
  return m;
}

sensor_msgs::PointCloud2 depthCloud(const DepthImage& depth, const RgbImage& rgb, const CameraIntrinsics& camera) {
  if (depth.width != camera.width || depth.height != camera.height)
    throw ParameterError("depthCloud: the depth image is " + std::to_string(depth.width) + "x" +
                         std::to_string(depth.height) + ", the camera " + std::to_string(camera.width) + "x" +
                         std::to_string(camera.height));
  const bool with_rgb = !rgb.data.empty();
  if (with_rgb && (rgb.width != depth.width || rgb.height != depth.height))
    throw ParameterError("depthCloud: the RGB image is not the depth image's size");
  sensor_msgs::PointCloud2 m = organizedCloud(depth.width, depth.height, with_rgb);
  m.is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  sensor_msgs::PointCloud2Iterator<float> x(m, "x"), y(m, "y"), z(m, "z");
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u, ++x, ++y, ++z) {
      const std::size_t i = static_cast<std::size_t>(v) * depth.width + u;
      const std::uint16_t d = depth.data[i];
      if (d == 0) {
        *x = *y = *z = nan;
      } else {
        const float zf = static_cast<float>(d / camera.depth_scale);
        *z = zf;
        *x = static_cast<float>((u - camera.cx) * zf / camera.fx);
        *y = static_cast<float>((v - camera.cy) * zf / camera.fy);
      }
      if (with_rgb) {  // the openni convention: 0x00RRGGBB in the bytes of a float
        const std::uint32_t c = (std::uint32_t(rgb.data[3 * i]) << 16) | (std::uint32_t(rgb.data[3 * i + 1]) << 8) |
                                rgb.data[3 * i + 2];
        std::memcpy(&m.data[i * m.point_step + 12], &c, 4);
      }
    }
  }
  return m;
}

DepthImage cloudDepth(const sensor_msgs::PointCloud2& cloud, const CameraIntrinsics& camera, RgbImage* rgb) {
  const std::string bad = checkCloud(cloud, camera);
  if (!bad.empty()) throw DataError("cloud in frame '" + cloud.header.frame_id + "': " + bad);
  DepthImage depth;
  depth.width = camera.width;
  depth.height = camera.height;
  depth.channels = 1;
  depth.data.assign(static_cast<std::size_t>(camera.width) * camera.height, 0);
  int rgb_offset = -1;
  for (const auto& f : cloud.fields)
    if (f.name == "rgb" && f.count == 1 && f.offset + 4 <= cloud.point_step) rgb_offset = static_cast<int>(f.offset);
  if (rgb) {
    *rgb = RgbImage{};
    if (rgb_offset >= 0) {
      rgb->width = camera.width;
      rgb->height = camera.height;
      rgb->channels = 3;
      rgb->data.assign(depth.data.size() * 3, 0);
    }
  }
  sensor_msgs::PointCloud2ConstIterator<float> z(cloud, "z");
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u, ++z) {
      const std::size_t i = static_cast<std::size_t>(v) * camera.width + u;
      const double raw = std::round(static_cast<double>(*z) * camera.depth_scale);
      if (std::isfinite(raw) && raw > 0 && raw <= 65535) depth.data[i] = static_cast<std::uint16_t>(raw);
      if (rgb && rgb_offset >= 0) {
        std::uint32_t c;
        std::memcpy(&c, &cloud.data[static_cast<std::size_t>(v) * cloud.row_step + u * cloud.point_step + rgb_offset], 4);
        rgb->data[3 * i] = std::uint8_t(c >> 16);
        rgb->data[3 * i + 1] = std::uint8_t(c >> 8);
        rgb->data[3 * i + 2] = std::uint8_t(c);
      }
    }
  }
  return depth;
}

}  // namespace demoseg::ros1
