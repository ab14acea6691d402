// Diffs two frames of a dataset and prints what the move demolished: area, volumes and task progress.
// Usage: measure_demolition DATASET [BEFORE AFTER]   (frames default to 0 and 1; poses from the dataset)
#include <iostream>
#include <string>

#include <demoseg/change/sequence.hpp>
#include <demoseg/core/error.hpp>

int main(int argc, char** argv) {
  if (argc != 2 && argc != 4) {
    std::cerr << "usage: measure_demolition DATASET [BEFORE AFTER]\n";
    return 2;
  }
  try {
    namespace ch = demoseg::change;
    const auto ds = demoseg::io::Dataset::open(argv[1]);
    const std::size_t b = argc == 4 ? std::stoul(argv[2]) : 0, a = argc == 4 ? std::stoul(argv[3]) : 1;
    const auto poses = ch::datasetPoses(ds);  // ground truth if present, else odometry
    const auto before = ds.frame<pcl::PointXYZ>(b).cloud, after = ds.frame<pcl::PointXYZ>(a).cloud;
    const demoseg::Plane plane = poses.plane_k[b] ? *poses.plane_k[b] : ch::fitWallPlane(before);

    ch::DiffInput<pcl::PointXYZ> in{before, after, poses.T_0_k[b].inverse() * poses.T_0_k[a], plane};
    const auto diff = ch::ChangeDetector().run(in);

    ch::ProgressTracker progress(plane);
    progress.setInitial(ch::toScan<pcl::PointXYZ>(before, demoseg::Pose::Identity(), "before"));
    const auto step = progress.addStep(diff, demoseg::Pose::Identity());

    std::cout << "poses: " << poses.source << "\n"
              << "demolished area: " << diff.area_m2 * 1e4 << " cm^2 in " << diff.regions.size() << " region(s)\n"
              << "volume: convex " << diff.volume_convex_m3 * 1e6 << " cm^3, concave " << diff.volume_concave_m3 * 1e6
              << " cm^3, 2.5D " << diff.volume_25d_m3 * 1e6 << " cm^3\n"
              << "progress: " << step.fraction * 100 << " % of the visible wall (" << progress.initialWallArea()
              << " m^2)\n"
              << "time: " << diff.time_ms << " ms\n";
  } catch (const demoseg::Error& e) {
    std::cerr << "measure_demolition: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "measure_demolition: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
