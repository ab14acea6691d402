#pragma once
// Definitions of the templated parts of diff.hpp. Included by the library for its explicit instantiations
// (pcl::PointXYZ, pcl::PointXYZRGB); include it yourself for other point types.
#include <cmath>

#include "demoseg/change/diff.hpp"
#include "demoseg/core/error.hpp"

namespace demoseg::change {

template <typename PointT>
Scan toScan(const typename pcl::PointCloud<PointT>::ConstPtr& cloud, const Pose& T_common_cloud,
            const std::string& where) {
  if (!cloud) throw DataError(where + ": the cloud is null");
  Scan scan;
  // PCL's viewpoint convention: sensor_origin_ / sensor_orientation_ give the sensor pose in the cloud frame.
  Pose T_cloud_sensor = Pose::Identity();
  T_cloud_sensor.linear() = cloud->sensor_orientation_.template cast<double>().normalized().toRotationMatrix();
  T_cloud_sensor.translation() = cloud->sensor_origin_.template head<3>().template cast<double>();
  scan.T_common_sensor = T_common_cloud * T_cloud_sensor;
  const Eigen::Isometry3f T_sensor_cloud = T_cloud_sensor.inverse().template cast<float>();
  const bool identity = T_cloud_sensor.isApprox(Pose::Identity(), 1e-12);
  scan.points.resize(cloud->size());
  std::size_t finite = 0;
  for (std::size_t i = 0; i < cloud->size(); ++i) {
    const auto& p = (*cloud)[i];
    const Eigen::Vector3f q(p.x, p.y, p.z);
    const bool ok = std::isfinite(q.x()) && std::isfinite(q.y()) && std::isfinite(q.z());
    finite += ok;
    scan.points[i] = identity || !ok ? q : T_sensor_cloud * q;
  }
  if (finite == 0) {
    throw DataError(where + ": the cloud is empty (" + std::to_string(cloud->size()) +
                    " points, none finite); a diff needs a surface in both frames");
  }
  if (cloud->height > 1 && static_cast<std::size_t>(cloud->width) * cloud->height == cloud->size()) {
    scan.width = static_cast<int>(cloud->width);
    scan.height = static_cast<int>(cloud->height);
  }
  return scan;
}

template <typename PointT>
DiffResult ChangeDetector::run(const DiffInput<PointT>& input, const std::optional<Courses>& courses) const {
  const Scan before = toScan<PointT>(input.before, Pose::Identity(), "diff: before cloud");
  const Scan after = toScan<PointT>(input.after, input.T_before_after, "diff: after cloud");
  return run(before, after, input.plane, courses);
}

}  // namespace demoseg::change
