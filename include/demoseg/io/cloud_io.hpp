#pragma once
// Single point-cloud files (PCD ascii/binary/binary_compressed, PLY). The file is checked before PCL parses
// it, because PCL's readers report problems on the console and may return partial clouds.
#include <string>

#include <pcl/point_cloud.h>

namespace demoseg::io {

/// Loads a .pcd or .ply file (by extension). Throws IoError naming the file and the problem for a missing,
/// unreadable, truncated or malformed file, or one with no x/y/z fields. Explicitly instantiated for
/// pcl::PointXYZ and pcl::PointXYZRGB.
template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr loadCloud(const std::string& path);

/// Writes binary PCD or binary PLY by extension; throws IoError on failure.
template <typename PointT>
void saveCloud(const std::string& path, const pcl::PointCloud<PointT>& cloud);

}  // namespace demoseg::io
