#pragma once
// Depth image -> organized point cloud. Declaration only: the definition is in impl/backproject.hpp and is
// explicitly instantiated in src/ for pcl::PointXYZ and pcl::PointXYZRGB, so users of those types do not
// compile it again.
#include <pcl/point_cloud.h>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"

namespace demoseg::io {

/// Back-projects `depth` (raw units, / camera.depth_scale = metres along z) into an organized cloud of
/// camera.width x camera.height points in the camera frame. Pixels with no reading become NaN points and
/// the cloud is marked not dense. `rgb` (optional, same size, 3 channels) colours the points when PointT
/// has colour. Throws ParameterError if the sizes disagree.
template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr backproject(const DepthImage& depth, const CameraIntrinsics& camera,
                                                  const RgbImage* rgb = nullptr);

}  // namespace demoseg::io
