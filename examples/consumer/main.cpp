// Uses the installed headers, the explicitly instantiated templates and the I/O of demoseg::core.
#include <cmath>
#include <iostream>

#include <pcl/point_types.h>

#include <demoseg/demoseg.hpp>

int main() {
  demoseg::CameraIntrinsics cam{32, 24, 29.0, 29.0, 15.5, 11.5, 5000.0};
  demoseg::DepthImage depth(32, 24, 1, 5000);  // a wall 1 m in front of the camera
  const auto cloud = demoseg::io::backproject<pcl::PointXYZRGB>(depth, cam);
  const demoseg::Plane wall(Eigen::Vector3d(0, 0, -1), 1.0);
  double worst = 0;
  for (const auto& p : *cloud) worst = std::max(worst, std::abs(wall.signedDistance(p.getVector3fMap().cast<double>())));
  try {
    demoseg::io::Dataset::open("/nonexistent");
    return 1;
  } catch (const demoseg::IoError&) {
  }
  std::cout << "consumer: demoseg " << demoseg::version_string() << ", " << cloud->size()
            << " points, max distance to wall " << worst << " m\n";
  if (worst > 1e-6) return 1;
  std::cout << "consumer: ok\n";
  return 0;
}
