#pragma once
#include <limits>
#include <string>

#include <pcl/point_types.h>
#include <pcl/type_traits.h>

#include "demoseg/core/error.hpp"
#include "demoseg/io/backproject.hpp"

namespace demoseg::io {

namespace detail {
template <typename PointT>
inline void setColour(PointT& p, const RgbImage* rgb, std::size_t idx) {
  if constexpr (pcl::traits::has_color_v<PointT>) {
    if (rgb) {
      p.r = rgb->data[idx * 3 + 0];
      p.g = rgb->data[idx * 3 + 1];
      p.b = rgb->data[idx * 3 + 2];
      p.a = 255;
    } else {
      p.r = p.g = p.b = 0;
      p.a = 255;
    }
  } else {
    (void)p;
    (void)rgb;
    (void)idx;
  }
}
}  // namespace detail

template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr backproject(const DepthImage& depth, const CameraIntrinsics& camera,
                                                  const RgbImage* rgb) {
  camera.validate("backproject");
  if (depth.width != camera.width || depth.height != camera.height || depth.channels != 1) {
    throw ParameterError("backproject: depth image is " + std::to_string(depth.width) + "x" +
                         std::to_string(depth.height) + "x" + std::to_string(depth.channels) +
                         " but the camera is " + std::to_string(camera.width) + "x" +
                         std::to_string(camera.height) + "x1");
  }
  if (rgb && (rgb->width != depth.width || rgb->height != depth.height || rgb->channels != 3)) {
    throw ParameterError("backproject: RGB image is " + std::to_string(rgb->width) + "x" +
                         std::to_string(rgb->height) + "x" + std::to_string(rgb->channels) +
                         ", expected the depth image's size with 3 channels");
  }
  auto cloud = pcl::make_shared<pcl::PointCloud<PointT>>(camera.width, camera.height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double inv_scale = 1.0 / camera.depth_scale;
  const double inv_fx = 1.0 / camera.fx, inv_fy = 1.0 / camera.fy;
  bool dense = true;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const std::size_t idx = static_cast<std::size_t>(v) * camera.width + u;
      PointT& p = (*cloud)[idx];
      const std::uint16_t raw = depth.data[idx];
      if (raw == 0) {
        p.x = p.y = p.z = nan;
        dense = false;
      } else {
        const double z = raw * inv_scale;
        p.x = static_cast<float>((u - camera.cx) * z * inv_fx);
        p.y = static_cast<float>((v - camera.cy) * z * inv_fy);
        p.z = static_cast<float>(z);
      }
      detail::setColour(p, rgb, idx);
    }
  }
  cloud->is_dense = dense;
  return cloud;
}

}  // namespace demoseg::io
