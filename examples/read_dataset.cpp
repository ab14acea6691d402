// Reads every frame of a dataset folder (or TUM RGB-D sequence) as organized PCL clouds, the way a robot
// stack feeds demoseg. Usage: read_dataset DATASET
#include <cmath>
#include <iostream>

#include <pcl/point_types.h>

#include <demoseg/demoseg.hpp>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: read_dataset DATASET\n";
    return 2;
  }
  try {
    const auto ds = demoseg::io::Dataset::open(argv[1]);
    for (std::size_t k = 0; k < ds.size(); ++k) {
      const auto frame = ds.frame<pcl::PointXYZRGB>(k);
      std::size_t valid = 0;
      for (const auto& p : *frame.cloud) valid += std::isfinite(p.z);
      const auto t = frame.odometry.translation();
      std::cout << "frame " << k << " t=" << frame.timestamp << "s valid=" << valid << " odom=(" << t.x() << ", "
                << t.y() << ", " << t.z() << ")\n";
    }
  } catch (const demoseg::Error& e) {
    std::cerr << "read_dataset: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
