#pragma once
#include <atomic>
#include <cmath>
#include <string>

#include "demoseg/core/error.hpp"
#include "demoseg/registration/preprocess.hpp"

namespace demoseg {

namespace detail {
std::uint64_t nextScanId();
}

template <typename PointT>
ScanView prepareScan(const pcl::PointCloud<PointT>& cloud, const CameraIntrinsics& camera, const ScanParams& params,
                     const Pose& odometry, double timestamp) {
  camera.validate("prepareScan");
  if (cloud.width != static_cast<std::uint32_t>(camera.width) ||
      cloud.height != static_cast<std::uint32_t>(camera.height)) {
    throw ParameterError("prepareScan: the cloud is " + std::to_string(cloud.width) + "x" +
                         std::to_string(cloud.height) + " but the camera is " + std::to_string(camera.width) +
                         "x" + std::to_string(camera.height) + " (an organized cloud is required)");
  }
  ScanView view;
  view.id = detail::nextScanId();
  view.camera = camera;
  view.odometry = odometry;
  view.timestamp = timestamp;
  view.points.resize(cloud.size());
  const float zmin = static_cast<float>(params.min_range_m), zmax = static_cast<float>(params.max_range_m);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud[i];
    const bool ok = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && p.z >= zmin && p.z <= zmax;
    view.points[i] = ok ? Eigen::Vector3f(p.x, p.y, p.z) : ScanView::nanPoint();
  }
  finalizeScan(view, params);
  return view;
}

template <typename PointT>
CameraIntrinsics estimateIntrinsics(const pcl::PointCloud<PointT>& cloud) {
  if (!cloud.isOrganized()) throw DataError("estimateIntrinsics: the cloud is not organized");
  // u = fx * (x/z) + cx and v = fy * (y/z) + cy: two independent 2-parameter linear fits.
  Eigen::Matrix2d Au = Eigen::Matrix2d::Zero(), Av = Eigen::Matrix2d::Zero();
  Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
  std::size_t n = 0;
  for (std::uint32_t v = 0; v < cloud.height; ++v)
    for (std::uint32_t u = 0; u < cloud.width; ++u) {
      const auto& p = cloud.at(u, v);
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || p.z <= 0) continue;
      const double a = p.x / p.z, b = p.y / p.z;
      Au += Eigen::Vector2d(a, 1) * Eigen::RowVector2d(a, 1);
      bu += Eigen::Vector2d(a, 1) * u;
      Av += Eigen::Vector2d(b, 1) * Eigen::RowVector2d(b, 1);
      bv += Eigen::Vector2d(b, 1) * v;
      ++n;
    }
  if (n < 100) throw DataError("estimateIntrinsics: fewer than 100 valid points (" + std::to_string(n) + ")");
  const Eigen::Vector2d su = Au.ldlt().solve(bu), sv = Av.ldlt().solve(bv);
  CameraIntrinsics c;
  c.width = static_cast<int>(cloud.width);
  c.height = static_cast<int>(cloud.height);
  c.fx = su[0];
  c.cx = su[1];
  c.fy = sv[0];
  c.cy = sv[1];
  c.depth_scale = 1000.0;
  if (!(c.fx > 10 && c.fy > 10 && std::isfinite(c.cx) && std::isfinite(c.cy))) {
    throw DataError("estimateIntrinsics: the cloud does not look like a pinhole depth image (fx " +
                    std::to_string(c.fx) + ", fy " + std::to_string(c.fy) + ")");
  }
  return c;
}

}  // namespace demoseg
