#include "demoseg/registration/impl/preprocess.hpp"

#include <algorithm>
#include <cstring>
#include <limits>

#include <Eigen/Eigenvalues>
#include <pcl/point_types.h>

namespace demoseg {

namespace detail {
std::uint64_t nextScanId() {
  static std::atomic<std::uint64_t> counter{0};
  return ++counter;
}
}  // namespace detail

namespace {

// Voxel keys: 21 bits per axis around the camera, +-10 km at 1 cm, far beyond any depth sensor. The offset
// is added in double so that the truncation is a floor (float would lose the low bits at 2^20). (A float
// version with an int32 floor correction took 2.7 times the instructions: GCC branches on the correction.)
inline std::uint64_t voxelKey(const Eigen::Vector3f& p, double inv) {
  const auto q = [inv](float x) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(x * inv + 1048576.0)) & 0x1FFFFF;
  };
  return q(p.x()) | (q(p.y()) << 21) | (q(p.z()) << 42);
}

// Open-addressing hash of voxel key -> slot, kept per thread and reused from frame to frame: at 30 Hz a
// node-based map's allocations and cache misses were most of the preparation time.
class VoxelAccumulator {
 public:
  void reset(std::size_t expected) {
    std::size_t cap = std::max<std::size_t>(1024, table_.size());  // never shrinks: no reallocation per frame
    while (cap < 2 * expected) cap <<= 1;
    if (table_.size() != cap) {
      table_.assign(cap, Entry{});
      stamp_ = 0;
    }
    // An entry is occupied only if it carries this pass's stamp: clearing the table is one increment, not a
    // memset of it per pass.
    if (++stamp_ == 0) {
      std::fill(table_.begin(), table_.end(), Entry{});
      stamp_ = 1;
    }
    sums_.clear();
  }
  void add(std::uint64_t key, const Eigen::Vector4f& sum) { sums_[find(key)] += sum; }
  std::size_t size() const { return sums_.size(); }
  void centroids(std::vector<Eigen::Vector3f>& out) const {
    out.clear();
    out.reserve(sums_.size());
    for (const auto& s : sums_) out.emplace_back(s.head<3>() / s[3]);
  }

  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  // never a key: keys use 63 bits

 private:
  // Key, slot and stamp side by side: a probe touches one 16-byte entry, not three arrays.
  struct Entry {
    std::uint64_t key = 0;
    std::uint32_t slot = 0, stamp = 0;
  };
  static std::size_t hash(std::uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return static_cast<std::size_t>(k);
  }
  std::uint32_t find(std::uint64_t key) {
    if (2 * (sums_.size() + 1) > table_.size()) grow();
    const std::size_t mask = table_.size() - 1;
    std::size_t h = hash(key) & mask;
    while (table_[h].stamp == stamp_ && table_[h].key != key) h = (h + 1) & mask;
    Entry& e = table_[h];
    if (e.stamp != stamp_) {
      e.stamp = stamp_;
      e.key = key;
      e.slot = static_cast<std::uint32_t>(sums_.size());
      sums_.emplace_back(0, 0, 0, 0);
    }
    return e.slot;
  }
  void grow() {
    std::vector<Entry> old(table_.size() * 2);
    old.swap(table_);
    const std::uint32_t old_stamp = stamp_;
    stamp_ = 1;
    const std::size_t mask = table_.size() - 1;
    for (const Entry& e : old) {
      if (e.stamp != old_stamp) continue;
      std::size_t h = hash(e.key) & mask;
      while (table_[h].stamp == stamp_) h = (h + 1) & mask;
      table_[h] = Entry{e.key, e.slot, stamp_};
    }
  }
  std::vector<Entry> table_;
  std::uint32_t stamp_ = 0;
  // xyz sum + count, in first-seen order. Single precision holds: a voxel gathers at most a few hundred
  // points of a few metres, so the sums keep ~1e-5 relative precision, micrometres.
  std::vector<Eigen::Vector4f> sums_;
};

// Not inlined on purpose: inlined, GCC specialises the hash's find() for this thread_local object and, in
// a shared library, pays a __tls_get_addr call on every insertion (a tenth of the voxel pass).
// Two per thread: the leaf search keeps the best pass so far while it tries the next rung.
[[gnu::noinline]] VoxelAccumulator& accumulator(int which = 0) {
  thread_local VoxelAccumulator acc[2];
  return acc[which & 1];
}

// Sums runs of consecutive points that share a voxel in registers and adds each run once: along an image
// row most neighbours share one (a 1.5 cm leaf spans ~5 pixels at 1.5 m), and a per-point read-modify-write
// of the voxel's sum was a store-to-load dependency chain.
std::size_t voxelize(const std::vector<Eigen::Vector3f>& points, double leaf_m, std::size_t expected,
                     VoxelAccumulator& acc) {
  const double inv = 1.0 / leaf_m;
  acc.reset(expected);
  std::uint64_t run_key = VoxelAccumulator::kEmpty;
  Eigen::Vector4f run = Eigen::Vector4f::Zero();
  for (const auto& p : points) {
    if (!ScanView::valid(p)) continue;
    const std::uint64_t key = voxelKey(p, inv);
    if (key != run_key) {
      if (run_key != VoxelAccumulator::kEmpty) acc.add(run_key, run);
      run_key = key;
      run.setZero();
    }
    run += Eigen::Vector4f(p.x(), p.y(), p.z(), 1.0f);
  }
  if (run_key != VoxelAccumulator::kEmpty) acc.add(run_key, run);
  return acc.size();
}

}  // namespace

std::vector<Eigen::Vector3f> voxelCentroids(const std::vector<Eigen::Vector3f>& points, double leaf_m) {
  if (!(leaf_m > 0)) throw ParameterError("voxelCentroids: leaf size must be > 0 m");
  voxelize(points, leaf_m, points.size() / 16, accumulator());
  std::vector<Eigen::Vector3f> out;
  accumulator().centroids(out);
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

namespace {

void computeNormals(ScanView& view, const ScanParams& params) {
  const int lw = view.level_width, lh = view.level_height, s = view.level_scale;
  thread_local Moments cached;  // 10 doubles per level pixel: reused, not reallocated per reference frame
  Moments& mom = cached;        // the parallel loop must see this thread's instance, not its own
  mom.build(view.level_points, lw, lh);
  view.level_normals.assign(view.level_points.size(), ScanView::nanPoint());
  const double f_level = view.camera.fx / s;
#pragma omp parallel for schedule(static) num_threads(params.threads) if (params.threads > 1)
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
}

// The smallest leaf of the ladder initial_leaf * 1.25^k whose voxel sample is under budget. The voxels
// gather the level points (every level_scale-th pixel each way, a QVGA frame at scale 2): at the leaves the
// budget asks for (1.5-2 cm) a voxel still holds several of them, and a quarter of the points is the
// difference between 3 ms and 12 ms a frame. The search starts at the rung the previous frame on this
// thread ended on (the scene changes little between frames) and proves minimality by one pass at the rung
// below: two passes a frame instead of three from the finest leaf. The hint changes only the passes tried,
// not the answer, so a frame's sample does not depend on what came before it (counts fall monotonically
// with the leaf). Going up, the 1/leaf^2 law of a surface predicts the jump.
void sampleVoxels(ScanView& view, const ScanParams& params) {
  thread_local int hint = 0;
  const double log_step2 = 2.0 * std::log(1.25);
  const std::size_t budget = params.max_samples;
  auto leafAt = [&](int rung) { return params.initial_leaf_m * std::pow(1.25, rung); };
  auto rungFor = [&](std::size_t count) {
    return static_cast<int>(std::ceil(std::log(static_cast<double>(count) / budget) / log_step2 - 1e-9));
  };
  constexpr int kMaxRung = 40;
  int rung = std::clamp(hint, 0, kMaxRung);
  int cur = 0;  // accumulator holding `rung`'s pass
  std::size_t count = voxelize(view.level_points, leafAt(rung), budget, accumulator(cur));
  // Up until under budget; the rung we leave behind is over it, which proves minimality if we stepped by one.
  int proven_over = -1;
  while (count > budget && rung < kMaxRung) {
    const int next = std::min(kMaxRung, rung + std::max(1, rungFor(count)));
    proven_over = next - 1 == rung ? rung : -1;
    rung = next;
    count = voxelize(view.level_points, leafAt(rung), budget, accumulator(cur));
  }
  // Down while the rung below is also under budget (or until a rung below is proven over).
  while (rung > 0 && proven_over != rung - 1) {
    const std::size_t below = voxelize(view.level_points, leafAt(rung - 1), budget, accumulator(cur + 1));
    if (below > budget) break;
    --rung;
    ++cur;
  }
  accumulator(cur).centroids(view.samples);
  view.sample_leaf_m = leafAt(rung);
  hint = rung;
}

}  // namespace

namespace {
void finalizeCounted(ScanView& view, const ScanParams& params, std::size_t valid_count) {
  const int W = view.camera.width, H = view.camera.height, s = params.level_scale;
  view.valid_count = valid_count;
  view.level_scale = s;
  view.level_width = W / s;
  view.level_height = H / s;
  const int lw = view.level_width, lh = view.level_height;
  view.level_points.resize(static_cast<std::size_t>(lw) * lh);
  for (int v = 0; v < lh; ++v)
    for (int u = 0; u < lw; ++u) view.level_points[static_cast<std::size_t>(v) * lw + u] = view.points[static_cast<std::size_t>(v * s) * W + u * s];
  view.icp_points.clear();
  const int step = params.icp_source_step;
  for (int v = step / 2; v < lh; v += step)
    for (int u = step / 2; u < lw; u += step) {
      const Eigen::Vector3f& p = view.level_points[static_cast<std::size_t>(v) * lw + u];
      if (ScanView::valid(p)) view.icp_points.push_back(p);
    }
  view.level_normals.clear();
  if (params.compute_normals) computeNormals(view, params);
  sampleVoxels(view, params);
}

void checkScanParams(const ScanParams& params) {
  if (params.level_scale < 1) throw ParameterError("ScanParams: level_scale must be >= 1");
  if (params.icp_source_step < 1) throw ParameterError("ScanParams: icp_source_step must be >= 1");
  if (params.threads < 1) throw ParameterError("ScanParams: threads must be >= 1");
}
}  // namespace

void finalizeScan(ScanView& view, const ScanParams& params) {
  checkScanParams(params);
  finalizeCounted(view, params,
                  static_cast<std::size_t>(std::count_if(view.points.begin(), view.points.end(),
                                                         [](const Eigen::Vector3f& p) { return ScanView::valid(p); })));
}

void ensureNormals(ScanView& view, const ScanParams& params) {
  if (!view.hasNormals() && !view.level_points.empty()) computeNormals(view, params);
}

void prepareScanInto(ScanView& view, const DepthImage& depth, const CameraIntrinsics& camera, const ScanParams& params,
                     const Pose& odometry, double timestamp) {
  camera.validate("prepareScan");
  checkScanParams(params);
  if (depth.width != camera.width || depth.height != camera.height || depth.channels != 1) {
    throw ParameterError("prepareScan: the depth image is " + std::to_string(depth.width) + "x" +
                         std::to_string(depth.height) + "x" + std::to_string(depth.channels) + " but the camera is " +
                         std::to_string(camera.width) + "x" + std::to_string(camera.height) + "x1");
  }
  view.id = detail::nextScanId();
  view.camera = camera;
  view.odometry = odometry;
  view.timestamp = timestamp;
  const int W = camera.width, H = camera.height;
  view.points.resize(static_cast<std::size_t>(W) * H);
  // Rays per column and row: x = z (u - cx) / fx. The range gate is applied on the raw value.
  thread_local std::vector<float> rx_cache, ry_cache;
  std::vector<float>& rx = rx_cache;  // references: the parallel loop must see this thread's tables
  std::vector<float>& ry = ry_cache;
  rx.resize(W);
  ry.resize(H);
  for (int u = 0; u < W; ++u) rx[u] = static_cast<float>((u - camera.cx) / camera.fx);
  for (int v = 0; v < H; ++v) ry[v] = static_cast<float>((v - camera.cy) / camera.fy);
  const double raw_min = std::max(1.0, std::ceil(params.min_range_m * camera.depth_scale - 1e-9));
  const double raw_max = std::floor(params.max_range_m * camera.depth_scale + 1e-9);
  const auto lo = static_cast<int>(std::min(raw_min, 65536.0));
  const auto hi = static_cast<int>(std::clamp(raw_max, 0.0, 65535.0));
  const float inv_scale = static_cast<float>(1.0 / camera.depth_scale);
  std::uint32_t nan_bits;
  {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(&nan_bits, &nan, sizeof nan_bits);
  }
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "points are packed float triples");
  std::size_t valid = 0;
  // Branch-free, on the floats of the (packed, 3-float) points, so GCC vectorises it (checked with
  // -fopt-info-vec: 4 pixels a step); NaN * ray stays NaN.
  // Counting the readings here spares finalizeScan a pass over the 3.7 MB of points.
#pragma omp parallel for schedule(static) num_threads(params.threads) if (params.threads > 1) reduction(+ : valid)
  for (int v = 0; v < H; ++v) {
    const std::uint16_t* row = depth.data.data() + static_cast<std::size_t>(v) * W;
    float* out = view.points[static_cast<std::size_t>(v) * W].data();
    const float y = ry[v];
    const float* r = rx.data();
    std::uint32_t n = 0;
    for (int u = 0; u < W; ++u) {
      const int raw = row[u];  // signed: SSE2 converts int32 to float, not uint32
      const bool ok = (raw >= lo) & (raw <= hi);  // no short circuit: no branch
      // z, or NaN by bit masks (a select GCC does not if-convert here): all-ones mask where out of range.
      const float zf = static_cast<float>(raw) * inv_scale;
      std::uint32_t bits;
      std::memcpy(&bits, &zf, sizeof bits);
      const std::uint32_t bad = static_cast<std::uint32_t>(ok) - 1u;
      bits = (bits & ~bad) | (nan_bits & bad);
      float z;
      std::memcpy(&z, &bits, sizeof z);
      out[3 * u] = z * r[u];
      out[3 * u + 1] = z * y;
      out[3 * u + 2] = z;
      n += ok;
    }
    valid += n;
  }
  finalizeCounted(view, params, valid);
}

ScanView prepareScan(const DepthImage& depth, const CameraIntrinsics& camera, const ScanParams& params,
                     const Pose& odometry, double timestamp) {
  ScanView view;
  prepareScanInto(view, depth, camera, params, odometry, timestamp);
  return view;
}

template ScanView prepareScan<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>&, const CameraIntrinsics&,
                                            const ScanParams&, const Pose&, double);
template ScanView prepareScan<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>&, const CameraIntrinsics&,
                                               const ScanParams&, const Pose&, double);
template CameraIntrinsics estimateIntrinsics<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>&);
template CameraIntrinsics estimateIntrinsics<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>&);

}  // namespace demoseg
