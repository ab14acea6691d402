#pragma once
// PCD and PLY share the body: the file goes through demoseg::io::loadCloud for both point types; only
// demoseg::Error may come out, and every point of a cloud it returns must be readable (ASan checks).
#include <pcl/point_types.h>

#include "demoseg/core/error.hpp"
#include "demoseg/io/cloud_io.hpp"
#include "fuzz_support.hpp"

namespace demoseg::fuzz {

template <typename PointT>
void loadAndTouch(const std::string& path) {
  try {
    const auto cloud = io::loadCloud<PointT>(path);
    if (!cloud || cloud->size() != static_cast<std::size_t>(cloud->width) * cloud->height) std::abort();
    volatile float sum = 0;
    for (const auto& p : cloud->points) sum = sum + p.x + p.y + p.z;
  } catch (const demoseg::Error&) {
  }
}

inline int fuzzCloud(const char* name, const std::uint8_t* data, std::size_t size) {
  const std::string path = inputFile(name, data, size);
  loadAndTouch<pcl::PointXYZ>(path);
  loadAndTouch<pcl::PointXYZRGB>(path);
  return 0;
}

}  // namespace demoseg::fuzz
