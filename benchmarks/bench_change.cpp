// Speed of change detection (issue 5, item 6): a diff at 1 cm leaves on full 640x480 frames, and the hull
// volumes, as medians over repeated runs, with reference runs in the same process: PCL's octree change
// detector (pcl::octree::OctreePointCloudChangeDetector, the paper's [19]-style binary octree comparison,
// without the visibility test, the filtering or the area), OctoMap (octomap::OcTree: the two frames' occupied
// leaves, and the after frame's free space by ray casting, the way OctoMap learns it) and a naive
// std::unordered_set voxel comparison. OctoMap's leaves are checked against the diff's removed leaves.
// Accuracy with estimated poses (issue 5, item 5): for each DATASET given (simulated, with groundtruth.txt and
// scene.json's removed volumes, e.g. `demoseg simulate --scenario excavation --seed 2 --out /tmp/ex2`), every
// step's convex, concave and 2.5D volume with the propagator's estimated poses (odom-refined, as `demoseg
// segment` gives them), each method's error beside the 2.5D volume and its error with the true poses.
// Usage: bench_change [REPEATS] [DATASET ...]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <map>
#include <string>
#include <unordered_set>

#include <octomap/OcTree.h>
#include <pcl/octree/octree_pointcloud_changedetector.h>

#include "demoseg/change/diff.hpp"
#include "demoseg/change/hull_volume.hpp"
#include "demoseg/change/sequence.hpp"
#include "synthetic.hpp"

using namespace demoseg;
using Clock = std::chrono::steady_clock;

namespace {
double ms(Clock::time_point a) { return std::chrono::duration<double, std::milli>(Clock::now() - a).count(); }
// CPU time of this thread (ms): on the shared 2-core machine the wall time mostly measures the other jobs
// (load 2.5-7), the thread's CPU time what the diff itself costs.
double cpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Per step: truth, the estimated-pose volumes of every method with their errors, the true-pose 2.5D volume
// with its error; then each method's median |error| and worst error over the steps.
void accuracy(const std::string& folder) {
  const auto ds = io::Dataset::open(folder);
  if (!ds.hasGroundTruth()) {
    std::cout << "accuracy: " << folder << " has no groundtruth.txt; skipped\n";
    return;
  }
  const auto truth = change::datasetPoses(ds);
  const auto est = change::propagatedPoses(ds, "odom-refined");
  change::DiffParams tp;
  tp.hull = change::HullMode::None;
  const auto rt = change::runSequence(ds, truth, *truth.plane_k[0], tp);
  const auto re = change::runSequence(ds, est, *est.plane_k[0], change::DiffParams{});
  std::map<std::string, std::vector<double>> err;
  auto pct = [](double v, double t) { return 100.0 * (v / t - 1.0); };
  // Errors are against the volume dug where both frames look (scene.json's removed_volume_in_view_m3): no
  // diff can see the rest. The whole step's volume is printed beside it, with the 2.5D error against it.
  std::cout << "accuracy: " << folder << " (" << re.steps.size()
            << " steps; volumes cm^3, errors % against the truth in both frames' view)\n"
            << "  step in-view (whole) | estimated poses: convex (err)  concave (err)  2.5D (err) | true poses: 2.5D (err)"
               " | 2.5D est. vs whole\n";
  for (std::size_t k = 0; k < re.steps.size(); ++k) {
    const auto& e = re.steps[k].diff;
    const auto& t = rt.steps[k].diff;
    const auto whole = change::trueRemovedVolume(ds, re.steps[k].before, re.steps[k].after);
    const auto seen = change::trueRemovedVolumeInView(ds, re.steps[k].before, re.steps[k].after);
    const auto removed = seen ? seen : whole;
    if (!removed || *removed <= 0 || !whole) continue;
    const double v = *removed;
    err["2.5D (estimated poses) vs whole step"].push_back(pct(e.volume_25d_m3, *whole));
    err["convex (estimated poses)"].push_back(pct(e.volume_convex_m3, v));
    err["concave (estimated poses)"].push_back(pct(e.volume_concave_m3, v));
    err["2.5D (estimated poses)"].push_back(pct(e.volume_25d_m3, v));
    err["2.5D (true poses)"].push_back(pct(t.volume_25d_m3, v));
    std::printf("  %4zu %7.1f (%7.1f) | %7.1f (%+6.1f) %7.1f (%+6.1f) %7.1f (%+6.1f) | %7.1f (%+6.1f) | %+6.1f\n",
                re.steps[k].after, v * 1e6, *whole * 1e6,
                e.volume_convex_m3 * 1e6, pct(e.volume_convex_m3, v), e.volume_concave_m3 * 1e6, pct(e.volume_concave_m3, v),
                e.volume_25d_m3 * 1e6, pct(e.volume_25d_m3, v), t.volume_25d_m3 * 1e6, pct(t.volume_25d_m3, v),
                pct(e.volume_25d_m3, *whole));
  }
  for (const auto& [name, v] : err) {
    std::vector<double> a;
    for (double x : v) a.push_back(std::abs(x));
    const double worst = *std::max_element(v.begin(), v.end(), [](double x, double y) { return std::abs(x) < std::abs(y); });
    std::printf("  %-26s median |error| %5.1f %%, worst %+6.1f %%\n", name.c_str(), median(a), worst);
  }
}
}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(3, std::atoi(argv[1])) : 15;
  for (int k = 2; k < argc; ++k) accuracy(argv[k]);
  if (argc <= 2)
    std::cout << "accuracy: no DATASET given (bench_change REPEATS DATASET...: simulated excavation datasets)\n";
  test::SyntheticWall before, after;
  // Six bricks pushed out and a 4 cm deep bowl: a typical move's worth of change, 1 m from the wall.
  for (int i = 0; i < 3; ++i) after.boxes.push_back({Eigen::Vector3d(-0.2 + 0.07 * i, -0.1, 1.0), Eigen::Vector3d(-0.13 + 0.07 * i, -0.055, 1.035)});
  for (int i = 0; i < 3; ++i) after.boxes.push_back({Eigen::Vector3d(-0.2 + 0.07 * i, -0.055, 1.0), Eigen::Vector3d(-0.13 + 0.07 * i, -0.01, 1.035)});
  after.balls.push_back({Eigen::Vector3d(0.12, 0.05, 1.0 + 0.04 - 0.08), 0.08});
  const auto b = before.cloud(Pose::Identity(), 1), a = after.cloud(Pose::Identity(), 2);
  change::DiffInput<pcl::PointXYZ> in{b, a, Pose::Identity(), before.plane()};

  change::DiffParams no_hull;
  no_hull.hull = change::HullMode::None;
  // DEMOSEG_BENCH_DIFF_ONLY=1: only the diff (no hulls, no references), for a profiler such as
  // `valgrind --tool=callgrind`, whose instruction counts do not depend on the machine's load.
  if (const char* only = std::getenv("DEMOSEG_BENCH_DIFF_ONLY"); only && std::string(only) == "1") {
    std::vector<double> c;
    for (int r = 0; r < repeats; ++r) {
      const double c0 = cpuMs();
      change::ChangeDetector(no_hull).run(in);
      c.push_back(cpuMs() - c0);
    }
    std::cout << "diff only: " << repeats << " runs, thread CPU median " << median(c) << " ms\n";
    return 0;
  }
  std::vector<double> t_diff, t_full, t_hulls, t_convex, t_alpha, t_pcl, t_naive, t_octo, t_octo_ray;
  std::vector<double> c_diff, c_full, c_pcl;  // thread CPU times
  std::size_t octo_removed_ok = 0, octo_removed_total = 0;
  change::DiffResult last;
  std::map<std::string, std::vector<double>> t_stage;
  for (int r = 0; r < repeats; ++r) {
    auto t = Clock::now();
    double c = cpuMs();
    last = change::ChangeDetector(no_hull).run(in);
    t_diff.push_back(ms(t));
    c_diff.push_back(cpuMs() - c);
    for (const auto& [name, v] : last.stages_ms) t_stage[name].push_back(v);
    t = Clock::now();
    c = cpuMs();
    const auto full = change::ChangeDetector().run(in);
    t_full.push_back(ms(t));
    c_full.push_back(cpuMs() - c);
    t_hulls.push_back(full.stages_ms.at("hulls"));
    std::vector<Eigen::Vector3d> pts;
    for (const auto& p : full.xor_points) pts.push_back(p.cast<double>());
    t = Clock::now();
    change::convexHullVolume(pts);
    t_convex.push_back(ms(t));
    std::vector<Eigen::Vector3d> few(pts.begin(), pts.begin() + std::min<std::size_t>(3000, pts.size()));
    t = Clock::now();
    change::alphaShapeVolume(few, 4e-4);
    t_alpha.push_back(ms(t));
    // Reference 1: PCL's octree change detector at the same leaf size (two buffers, switchBuffers).
    t = Clock::now();
    c = cpuMs();
    pcl::octree::OctreePointCloudChangeDetector<pcl::PointXYZ> oct(0.01);
    oct.setInputCloud(b);
    oct.addPointsFromInputCloud();
    oct.switchBuffers();
    oct.setInputCloud(a);
    oct.addPointsFromInputCloud();
    std::vector<int> idx;
    oct.getPointIndicesFromNewVoxels(idx);
    t_pcl.push_back(ms(t));
    c_pcl.push_back(cpuMs() - c);
    // Reference 2: OctoMap. Occupied leaves of both frames (updateNode per point, no ray casting), then
    // the diff's removed leaves looked up: occupied before, not after.
    t = Clock::now();
    octomap::OcTree ob(0.01), oa(0.01);
    for (const auto& p : *b)
      if (std::isfinite(p.z)) ob.updateNode(octomap::point3d(p.x, p.y, p.z), true, true);
    for (const auto& p : *a)
      if (std::isfinite(p.z)) oa.updateNode(octomap::point3d(p.x, p.y, p.z), true, true);
    ob.updateInnerOccupancy();
    oa.updateInnerOccupancy();
    t_octo.push_back(ms(t));
    if (r == 0) {
      for (const auto& v : last.removed_leaves) {
        const int m = static_cast<int>(ob.coordToKey(0.0));  // tree_max_val: the key of coordinate 0
        const octomap::OcTreeKey k(static_cast<octomap::key_type>(v.x() + m), static_cast<octomap::key_type>(v.y() + m),
                                   static_cast<octomap::key_type>(v.z() + m));
        const auto* nb = ob.search(k);
        const auto* na = oa.search(k);
        octo_removed_ok += nb && ob.isNodeOccupied(nb) && !(na && oa.isNodeOccupied(na));
        ++octo_removed_total;
      }
      // Free space as OctoMap learns it: the after frame inserted with ray casting (discretized: one ray
      // per endpoint leaf, OctoMap's fastest mode). Once: it is far slower than the budget.
      t = Clock::now();
      octomap::Pointcloud scan;
      for (const auto& p : *a)
        if (std::isfinite(p.z)) scan.push_back(p.x, p.y, p.z);
      octomap::OcTree oray(0.01);
      oray.insertPointCloud(scan, octomap::point3d(0, 0, 0), -1.0, false, true);
      t_octo_ray.push_back(ms(t));
    }
    // Reference 3: naive voxel-set XOR with std::unordered_set.
    t = Clock::now();
    std::unordered_set<std::uint64_t> sb, sa;
    auto key = [](const pcl::PointXYZ& p) {
      return (static_cast<std::uint64_t>(std::floor(p.x * 100) + (1 << 20)) << 42) |
             (static_cast<std::uint64_t>(std::floor(p.y * 100) + (1 << 20)) << 21) |
             static_cast<std::uint64_t>(std::floor(p.z * 100) + (1 << 20));
    };
    for (const auto& p : *b) if (std::isfinite(p.z)) sb.insert(key(p));
    for (const auto& p : *a) if (std::isfinite(p.z)) sa.insert(key(p));
    std::size_t x = 0;
    for (auto k : sb) x += !sa.count(k);
    for (auto k : sa) x += !sb.count(k);
    t_naive.push_back(ms(t));
    if (x == 0) std::cerr << "";
  }
  std::cout << "bench_change: " << repeats << " repeats, 640x480 synthetic Kinect frames at 1 m, 1 cm leaves; "
            << last.before_points << " + " << last.after_points << " points, " << last.regions.size() << " regions, area "
            << last.area_m2 * 1e4 << " cm^2\n";
  std::cout << "  diff (no hulls)        median " << median(t_diff) << " ms (thread CPU " << median(c_diff) << " ms)\n"
            << "  diff + hulls           median " << median(t_full) << " ms (thread CPU " << median(c_full) << " ms; hull stage median " << median(t_hulls) << " ms)\n"
            << "  convex hull alone      median " << median(t_convex) << " ms on all XOR points\n"
            << "  alpha shape alone      median " << median(t_alpha) << " ms on 3000 points\n"
            << "  ref: PCL octree change median " << median(t_pcl) << " ms (thread CPU " << median(c_pcl) << " ms; ratio ours/PCL "
            << median(t_diff) / median(t_pcl) << " wall, " << median(c_diff) / median(c_pcl) << " CPU)\n"
            << "  ref: OctoMap OcTree     median " << median(t_octo) << " ms for the two frames' occupied leaves (updateNode per point), "
            << t_octo_ray[0] << " ms for the after frame with ray casting (insertPointCloud, discretized); the diff's "
            << octo_removed_ok << " of " << octo_removed_total << " removed leaves are occupied before and not after in OctoMap\n"
            << "  ref: unordered_set XOR median " << median(t_naive) << " ms (ratio ours/naive " << median(t_diff) / median(t_naive) << ")\n";
  std::cout << "  diff stages (medians, ms):";
  for (const auto& [name, v] : t_stage) std::cout << " " << name << " " << median(v);
  std::cout << "\n";
  return 0;
}
