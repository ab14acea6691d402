// Scan preparation against independent references: the depth-image fast path against the organized-cloud
// path (PCL's back-projection, then the float range gate), and the voxel sample against a std::map.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <tuple>

#include <pcl/point_types.h>

#include "demoseg/io/backproject.hpp"
#include "demoseg/registration/preprocess.hpp"

using namespace demoseg;

TEST_CASE("the depth path prepares the view the organized-cloud path does, range gate included", "[registration][scan]") {
  CameraIntrinsics cam;  // 640x480, depth_scale 5000
  DepthImage depth(cam.width, cam.height);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> any(0, 65535);
  const int lo = static_cast<int>(std::ceil(ScanParams{}.min_range_m * cam.depth_scale));   // 2000 = 0.4 m
  const int hi = static_cast<int>(std::floor(ScanParams{}.max_range_m * cam.depth_scale));  // 20000 = 4 m
  std::size_t expected_valid = 0;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      // A tilted wall from 1.1 to 2.4 m, with holes, and a sprinkling of readings at and beyond both gates.
      int raw = static_cast<int>(cam.depth_scale * (1.1 + 1.3 * u / cam.width + 0.2 * v / cam.height));
      const int k = (u * 7 + v * 13) % 97;
      if (k == 0) raw = 0;
      if (k == 1) raw = lo - 1;
      if (k == 2) raw = lo;
      if (k == 3) raw = hi;
      if (k == 4) raw = hi + 1;
      if (k == 5) raw = any(rng);
      depth.at(u, v) = static_cast<std::uint16_t>(raw);
      expected_valid += raw >= lo && raw <= hi;
    }
  const ScanView fast = prepareScan(depth, cam);
  const auto cloud = io::backproject<pcl::PointXYZ>(depth, cam);
  const ScanView ref = prepareScan(*cloud, cam);
  CHECK(fast.valid_count == expected_valid);
  CHECK(ref.valid_count == expected_valid);
  std::size_t mismatched_validity = 0;
  double worst = 0;
  for (std::size_t i = 0; i < fast.points.size(); ++i) {
    const bool a = ScanView::valid(fast.points[i]), b = ScanView::valid(ref.points[i]);
    mismatched_validity += a != b;
    // A valid point is the reading's depth along its pixel's ray, whichever path made it.
    if (a && b) worst = std::max(worst, static_cast<double>((fast.points[i] - ref.points[i]).norm()));
    if (!a) CHECK(std::isnan(fast.points[i].x()));
  }
  CHECK(mismatched_validity == 0);
  CHECK(worst < 1e-6);  // float rounding of a few metres
  CHECK(fast.level_width == ref.level_width);
  CHECK(fast.sample_leaf_m == ref.sample_leaf_m);
  CHECK(fast.samples.size() == Approx(static_cast<double>(ref.samples.size())).epsilon(0.001));
  CHECK(fast.samples.size() <= ScanParams{}.max_samples);
}

TEST_CASE("voxel centroids equal a std::map's, in first-seen order, across table growth", "[registration][scan]") {
  std::mt19937 rng(11);
  std::normal_distribution<float> g(0.0f, 1.5f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 200000; ++i) pts.emplace_back(g(rng), g(rng), 2.0f + g(rng));  // negative coordinates too
  pts.push_back(ScanView::nanPoint());
  const double leaf = 0.02;
  // The reference: floor(x / leaf) per axis in double, sums in double, order of first appearance.
  std::map<std::tuple<long, long, long>, std::size_t> index;
  std::vector<Eigen::Vector4d> sums;
  for (const auto& p : pts) {
    if (!ScanView::valid(p)) continue;
    const auto key = std::make_tuple(static_cast<long>(std::floor(p.x() / leaf)), static_cast<long>(std::floor(p.y() / leaf)),
                                     static_cast<long>(std::floor(p.z() / leaf)));
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, sums.size()).first;
      sums.emplace_back(0, 0, 0, 0);
    }
    sums[it->second] += Eigen::Vector4d(p.x(), p.y(), p.z(), 1.0);
  }
  const std::vector<Eigen::Vector3f> got = voxelCentroids(pts, leaf);
  REQUIRE(got.size() == sums.size());
  REQUIRE(got.size() > 20000);  // far more voxels than the table's first size: it grew several times
  double worst = 0;
  for (std::size_t i = 0; i < got.size(); ++i)
    worst = std::max(worst, (got[i].cast<double>() - sums[i].head<3>() / sums[i][3]).norm());
  CHECK(worst < 1e-5);  // single-precision sums of a few points of a few metres
}
