// Explicit instantiations of the templated change-detection entry points for the library's point types.
#include <pcl/point_types.h>

#include "demoseg/change/diff.hpp"
#include "demoseg/change/impl/diff.hpp"

namespace demoseg::change {

#define DEMOSEG_CHANGE_INSTANTIATE(PointT)                                                                    \
  template Scan toScan<PointT>(const pcl::PointCloud<PointT>::ConstPtr&, const Pose&, const std::string&); \
  template DiffResult ChangeDetector::run<PointT>(const DiffInput<PointT>&, const std::optional<Courses>&) const;

DEMOSEG_CHANGE_INSTANTIATE(pcl::PointXYZ)
DEMOSEG_CHANGE_INSTANTIATE(pcl::PointXYZRGB)

#undef DEMOSEG_CHANGE_INSTANTIATE

}  // namespace demoseg::change
