// Explicit instantiations: users of these point types link them instead of compiling impl/ again.
#include "demoseg/io/impl/backproject.hpp"

#include <pcl/point_types.h>

namespace demoseg::io {
template pcl::PointCloud<pcl::PointXYZ>::Ptr backproject<pcl::PointXYZ>(const DepthImage&, const CameraIntrinsics&,
                                                                        const RgbImage*);
template pcl::PointCloud<pcl::PointXYZRGB>::Ptr backproject<pcl::PointXYZRGB>(const DepthImage&,
                                                                              const CameraIntrinsics&,
                                                                              const RgbImage*);
}  // namespace demoseg::io
