#pragma once
// Segmenting one cloud with the first-frame logic (plane, labels, primitives). Organized clouds are used as
// they are, with intrinsics recovered from their own points. An unorganized cloud is first rendered into a
// virtual depth image seen from its sensor origin (PCD VIEWPOINT), because every stage relies on image
// neighbourhoods: the results are then expressed back in the cloud's frame.
#include <vector>

#include <pcl/point_cloud.h>

#include "demoseg/segmentation/propagator.hpp"

namespace demoseg {

struct SingleCloudResult {
  FrameResult frame;        ///< plane and obstacles in the cloud's frame; labels on the (virtual) image grid
  bool organized = true;
  CameraIntrinsics camera;  ///< of the grid the labels live on
  std::vector<std::uint8_t> point_labels;  ///< one dataset code per input point
};

/// Throws DataError if the cloud has too few points or no wall plane. Explicitly instantiated for
/// pcl::PointXYZ and pcl::PointXYZRGB.
template <typename PointT>
SingleCloudResult segmentCloud(const pcl::PointCloud<PointT>& cloud, const PropagatorParams& params = variantParams("odom-refined"));

}  // namespace demoseg
