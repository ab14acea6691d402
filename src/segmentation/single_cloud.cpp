#include "demoseg/segmentation/single_cloud.hpp"

#include <cmath>

#include <pcl/point_types.h>

#include "demoseg/core/error.hpp"

namespace demoseg {
namespace {

struct VirtualCamera {
  Pose T_cloud_cam = Pose::Identity();
  CameraIntrinsics camera;
};

// A pinhole at the sensor origin looking at the cloud's centroid, with about two pixels per point so the
// z-buffered image is dense enough for neighbourhoods without merging distinct surfaces.
template <typename PointT>
VirtualCamera virtualCamera(const pcl::PointCloud<PointT>& cloud, std::vector<Eigen::Vector3d>& cam_pts) {
  const Eigen::Vector3d o = cloud.sensor_origin_.template head<3>().template cast<double>();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (const auto& p : cloud)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) {
      c += Eigen::Vector3d(p.x, p.y, p.z);
      ++n;
    }
  if (n < 100) throw DataError("segmentCloud: only " + std::to_string(n) + " finite points (need 100)");
  c /= static_cast<double>(n);
  const Eigen::Vector3d z = (c - o).normalized();
  if (!z.allFinite()) throw DataError("segmentCloud: the cloud's centroid coincides with its sensor origin");
  const Eigen::Vector3d x = z.unitOrthogonal(), y = z.cross(x);
  VirtualCamera vc;
  vc.T_cloud_cam.linear().col(0) = x;
  vc.T_cloud_cam.linear().col(1) = y;
  vc.T_cloud_cam.linear().col(2) = z;
  vc.T_cloud_cam.translation() = o;
  const Pose T_cam_cloud = vc.T_cloud_cam.inverse();
  double ax = 1e-6, ay = 1e-6;
  cam_pts.clear();
  for (const auto& p : cloud) {
    const Eigen::Vector3d q = T_cam_cloud * Eigen::Vector3d(p.x, p.y, p.z);
    cam_pts.push_back(q);
    if (!(q.z() > 1e-3)) continue;
    ax = std::max(ax, std::abs(q.x() / q.z()));
    ay = std::max(ay, std::abs(q.y() / q.z()));
  }
  const double pixels = 2.0 * n;
  const double f = std::sqrt(pixels / (4.0 * ax * ay));
  vc.camera.width = std::clamp(static_cast<int>(std::ceil(2 * ax * f)) + 2, 16, 2048);
  vc.camera.height = std::clamp(static_cast<int>(std::ceil(2 * ay * f)) + 2, 16, 2048);
  vc.camera.fx = vc.camera.fy = f;
  vc.camera.cx = 0.5 * (vc.camera.width - 1);
  vc.camera.cy = 0.5 * (vc.camera.height - 1);
  return vc;
}

}  // namespace

template <typename PointT>
SingleCloudResult segmentCloud(const pcl::PointCloud<PointT>& cloud, const PropagatorParams& params) {
  SingleCloudResult out;
  Propagator prop(params);
  if (cloud.isOrganized() && cloud.height > 1) {
    out.organized = true;
    out.camera = estimateIntrinsics(cloud);
    out.frame = prop.process(cloud, out.camera);
    out.point_labels = out.frame.labels.data;
    return out;
  }
  out.organized = false;
  std::vector<Eigen::Vector3d> cam_pts;
  const VirtualCamera vc = virtualCamera(cloud, cam_pts);
  out.camera = vc.camera;
  pcl::PointCloud<pcl::PointXYZ> image(vc.camera.width, vc.camera.height, pcl::PointXYZ(NAN, NAN, NAN));
  for (const auto& q : cam_pts) {
    if (!(q.z() > 1e-3) || !q.allFinite()) continue;
    const int u = static_cast<int>(std::lround(vc.camera.fx * q.x() / q.z() + vc.camera.cx));
    const int v = static_cast<int>(std::lround(vc.camera.fy * q.y() / q.z() + vc.camera.cy));
    if (u < 0 || v < 0 || u >= vc.camera.width || v >= vc.camera.height) continue;
    auto& px = image.at(u, v);
    if (!std::isfinite(px.z) || q.z() < px.z) px = pcl::PointXYZ(q.x(), q.y(), q.z());
  }
  PropagatorParams p = params;
  // A sparse virtual image: relax the range gate (the cloud's units and distances are the user's).
  p.scan.min_range_m = 0.0;
  p.scan.max_range_m = 1e9;
  p.min_valid_points = 100;
  Propagator virt(p);
  FrameResult r = virt.process(image, vc.camera);
  // Per-point labels with the same rule, on the input points themselves.
  ScanView pts;
  pts.camera = CameraIntrinsics{static_cast<int>(cam_pts.size()), 1, 1, 1, 0, 0, 1};
  for (const auto& q : cam_pts) pts.points.push_back(q.allFinite() ? q.cast<float>() : ScanView::nanPoint());
  ClassifyParams cp = p.classify;
  cp.remove_isolated = false;
  out.point_labels = classifyPoints(pts, r.plane, nullptr, cp, p.registration.noise).data;
  r.plane = r.plane.transformed(vc.T_cloud_cam);
  for (auto& o : r.obstacles) {
    o.cylinder = o.cylinder.transformed(vc.T_cloud_cam);
    o.box.center = vc.T_cloud_cam * o.box.center;
    o.box.axes = vc.T_cloud_cam.linear() * o.box.axes;
  }
  out.frame = std::move(r);
  return out;
}

template SingleCloudResult segmentCloud<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>&, const PropagatorParams&);
template SingleCloudResult segmentCloud<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>&, const PropagatorParams&);

}  // namespace demoseg
