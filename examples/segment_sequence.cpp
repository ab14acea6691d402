// How a robot stack uses the segmentation-plane propagator: construct it with a variant, feed it each frame
// (an organized cloud with its odometry pose), and read the plane, the labels and the obstacle primitives.
// Usage: segment_sequence DATASET [VARIANT]
#include <iostream>

#include <pcl/point_types.h>

#include <demoseg/core/error.hpp>
#include <demoseg/io/dataset.hpp>
#include <demoseg/segmentation/propagator.hpp>

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::cerr << "usage: segment_sequence DATASET [odom-refined|odom-naive|odom-naive-nofeedback|sac-ia]\n";
    return 2;
  }
  try {
    const auto dataset = demoseg::io::Dataset::open(argv[1]);
    demoseg::Propagator propagator(demoseg::variantParams(argc == 3 ? argv[2] : "odom-refined"));
    std::size_t lost = 0;
    for (std::size_t k = 0; k < dataset.size(); ++k) {
      // On the robot this is the Kinect frame and the base odometry (camera-to-world) at that instant.
      const auto frame = dataset.frame<pcl::PointXYZRGB>(k);
      const demoseg::FrameResult r = propagator.process(*frame.cloud, dataset.camera(), frame.odometry, frame.timestamp);
      if (r.status == demoseg::FrameStatus::Lost) {
        // Tracking lost: the last good state is kept; do not act on this frame's plane.
        ++lost;
        std::cout << "frame " << k << ": LOST (" << r.message << ")\n";
        continue;
      }
      std::size_t obstacle_pixels = 0;
      for (auto l : r.labels.data) obstacle_pixels += l == demoseg::kObstacle;
      std::cout << "frame " << k << " [" << demoseg::toString(r.status) << "] plane " << r.plane.coeffs.transpose()
                << ", " << obstacle_pixels << " obstacle pixels";
      for (const auto& o : r.obstacles) {
        if (o.type == demoseg::Obstacle::Type::Cylinder)
          std::cout << ", tube r=" << o.cylinder.radius * 100 << " cm L=" << o.cylinder.length * 100 << " cm";
        else
          std::cout << ", box " << 200 * o.box.half_extents.x() << " cm";
      }
      std::cout << ", " << r.time_ms << " ms\n";
    }
    std::cout << "segment_sequence: " << dataset.size() << " frames, " << lost << " lost\n";
    return 0;
  } catch (const demoseg::Error& e) {
    std::cerr << "segment_sequence: " << e.what() << "\n";
    return 1;
  }
}
