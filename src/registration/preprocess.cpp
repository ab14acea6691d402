#include "demoseg/registration/impl/preprocess.hpp"

#include <algorithm>
#include <unordered_map>

#include <Eigen/Eigenvalues>
#include <pcl/point_types.h>

namespace demoseg {

namespace detail {
std::uint64_t nextScanId() {
  static std::atomic<std::uint64_t> counter{0};
  return ++counter;
}
}  // namespace detail

std::vector<Eigen::Vector3f> voxelCentroids(const std::vector<Eigen::Vector3f>& points, double leaf_m) {
  if (!(leaf_m > 0)) throw ParameterError("voxelCentroids: leaf size must be > 0 m");
  const double inv = 1.0 / leaf_m;
  std::unordered_map<std::uint64_t, std::uint32_t> index;
  index.reserve(points.size() / 4 + 16);
  std::vector<Eigen::Vector4d> sums;  // xyz sum + count
  for (const auto& p : points) {
    if (!ScanView::valid(p)) continue;
    // 21 bits per axis around the camera: +-10 km at 1 cm, far beyond any depth sensor.
    const auto q = [inv](float x) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x * inv)) + (1 << 20)) & 0x1FFFFF; };
    const std::uint64_t key = q(p.x()) | (q(p.y()) << 21) | (q(p.z()) << 42);
    auto [it, inserted] = index.try_emplace(key, static_cast<std::uint32_t>(sums.size()));
    if (inserted) sums.emplace_back(0, 0, 0, 0);
    sums[it->second] += Eigen::Vector4d(p.x(), p.y(), p.z(), 1.0);
  }
  std::vector<Eigen::Vector3f> out;
  out.reserve(sums.size());
  for (const auto& s : sums) out.emplace_back((s.head<3>() / s[3]).cast<float>());
  return out;
}

namespace {

// Integral images of the first and second moments over valid level points: any window's covariance in O(1),
// so the window can follow the depth (a fixed metric radius on the surface).
struct Moments {
  int w = 0, h = 0;
  std::vector<double> m;  // (w+1)*(h+1) * 10: n, x, y, z, xx, xy, xz, yy, yz, zz
  double* at(int u, int v) { return &m[(static_cast<std::size_t>(v) * (w + 1) + u) * 10]; }
  void build(const std::vector<Eigen::Vector3f>& pts, int width, int height) {
    w = width;
    h = height;
    m.assign(static_cast<std::size_t>(w + 1) * (h + 1) * 10, 0.0);
    for (int v = 0; v < h; ++v) {
      double row[10] = {0};
      for (int u = 0; u < w; ++u) {
        const Eigen::Vector3f& p = pts[static_cast<std::size_t>(v) * w + u];
        if (ScanView::valid(p)) {
          const double x = p.x(), y = p.y(), z = p.z();
          const double add[10] = {1, x, y, z, x * x, x * y, x * z, y * y, y * z, z * z};
          for (int k = 0; k < 10; ++k) row[k] += add[k];
        }
        double* dst = at(u + 1, v + 1);
        const double* up = at(u + 1, v);
        for (int k = 0; k < 10; ++k) dst[k] = up[k] + row[k];
      }
    }
  }
  void window(int u0, int v0, int u1, int v1, double out[10]) {  // inclusive pixel bounds
    const double* a = at(u1 + 1, v1 + 1);
    const double* b = at(u0, v1 + 1);
    const double* c = at(u1 + 1, v0);
    const double* d = at(u0, v0);
    for (int k = 0; k < 10; ++k) out[k] = a[k] - b[k] - c[k] + d[k];
  }
};

}  // namespace

void finalizeScan(ScanView& view, const ScanParams& params) {
  if (params.level_scale < 1) throw ParameterError("ScanParams: level_scale must be >= 1");
  const int W = view.camera.width, H = view.camera.height, s = params.level_scale;
  view.valid_count = static_cast<std::size_t>(
      std::count_if(view.points.begin(), view.points.end(), [](const Eigen::Vector3f& p) { return ScanView::valid(p); }));
  view.level_scale = s;
  view.level_width = W / s;
  view.level_height = H / s;
  const int lw = view.level_width, lh = view.level_height;
  view.level_points.assign(static_cast<std::size_t>(lw) * lh, ScanView::nanPoint());
  for (int v = 0; v < lh; ++v)
    for (int u = 0; u < lw; ++u) view.level_points[static_cast<std::size_t>(v) * lw + u] = view.points[static_cast<std::size_t>(v * s) * W + u * s];

  Moments mom;
  mom.build(view.level_points, lw, lh);
  view.level_normals.assign(view.level_points.size(), ScanView::nanPoint());
  const double f_level = view.camera.fx / s;
  for (int v = 0; v < lh; ++v)
    for (int u = 0; u < lw; ++u) {
      const Eigen::Vector3f& p = view.level_points[static_cast<std::size_t>(v) * lw + u];
      if (!ScanView::valid(p)) continue;
      // The metric radius grows like the noise (z^2) beyond 1 m, so far normals stay as reliable as near ones.
      const double radius_m = params.normal_radius_m * std::max(1.0, static_cast<double>(p.z() * p.z()));
      const int r = std::clamp(static_cast<int>(std::lround(radius_m * f_level / p.z())), 1, 12);
      double m[10];
      mom.window(std::max(0, u - r), std::max(0, v - r), std::min(lw - 1, u + r), std::min(lh - 1, v + r), m);
      const double n = m[0];
      if (n < 6) continue;
      const Eigen::Vector3d mean(m[1] / n, m[2] / n, m[3] / n);
      Eigen::Matrix3d C;
      C << m[4] / n - mean.x() * mean.x(), m[5] / n - mean.x() * mean.y(), m[6] / n - mean.x() * mean.z(),
          0, m[7] / n - mean.y() * mean.y(), m[8] / n - mean.y() * mean.z(), 0, 0, m[9] / n - mean.z() * mean.z();
      C(1, 0) = C(0, 1);
      C(2, 0) = C(0, 2);
      C(2, 1) = C(1, 2);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(C);
      const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);
      const double sum = ev.sum();
      if (!(sum > 0) || ev[0] / sum > params.max_curvature) continue;
      Eigen::Vector3d nrm = es.eigenvectors().col(0);
      if (nrm.dot(p.cast<double>()) > 0) nrm = -nrm;  // toward the camera
      view.level_normals[static_cast<std::size_t>(v) * lw + u] = nrm.cast<float>();
    }

  double leaf = params.initial_leaf_m;
  view.samples = voxelCentroids(view.points, leaf);
  for (int i = 0; i < 30 && view.samples.size() > params.max_samples; ++i) {
    leaf *= 1.25;
    view.samples = voxelCentroids(view.points, leaf);
  }
  view.sample_leaf_m = leaf;
}

template ScanView prepareScan<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>&, const CameraIntrinsics&,
                                            const ScanParams&, const Pose&, double);
template ScanView prepareScan<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>&, const CameraIntrinsics&,
                                               const ScanParams&, const Pose&, double);
template CameraIntrinsics estimateIntrinsics<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>&);
template CameraIntrinsics estimateIntrinsics<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>&);

}  // namespace demoseg
