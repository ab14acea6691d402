#include "demoseg/segmentation/classify.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "demoseg/core/error.hpp"

namespace demoseg {

double obstacleMargin(double z, const ClassifyParams& p, const DepthNoiseModel& noise) {
  const double s = noise.sigma(z);
  return p.k_sigma * std::sqrt(s * s + p.plane_sigma_m * p.plane_sigma_m);
}

namespace {

// The region test of every pixel against the wall polygon, in O(1): D(q) = max over edges of the outward
// distance to the edge's line is what WallRegion::contains() compares with the margin, and it is
// 1-Lipschitz, so a grid of its values at cell centres decides every query farther than half a cell
// diagonal from the threshold; only the thin band around the polygon's (grown or shrunk) outline is tested
// exactly.
class RegionField {
 public:
  RegionField() = default;
  RegionField(const WallRegion& region, double max_margin_m) : polygon_(region.polygon), margin_(max_margin_m) {
    const auto& poly = region.polygon;
    if (poly.size() < 3) return;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d e = poly[(i + 1) % poly.size()] - poly[i];
      const double len = e.norm();
      if (len <= 0) continue;
      const Eigen::Vector2d out(e.y() / len, -e.x() / len);  // outward for a counter-clockwise polygon
      edges_.push_back({static_cast<float>(out.x()), static_cast<float>(out.y()), static_cast<float>(out.dot(poly[i]))});
    }
    if (edges_.empty()) return;
    Eigen::Vector2d lo = poly[0], hi = poly[0];
    for (const auto& q : poly) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    const double pad = std::max(0.0, max_margin_m) + 0.05;
    lo.array() -= pad;
    hi.array() += pad;
    const Eigen::Vector2d size = hi - lo;
    // 5 mm cells: building costs cells x edges (~1.5 M for a 2 x 1.5 m grid), but it happens only when the
    // polygon changes (the propagator grows it only by points beyond the noise); at 2 cm a fifth of the
    // frame's pixels fell in the undecided band around the outlines and took the loop over every edge.
    cell_ = std::max({0.005, size.x() / 1024.0, size.y() / 1024.0});
    gw_ = static_cast<int>(std::ceil(size.x() / cell_));
    gh_ = static_cast<int>(std::ceil(size.y() / cell_));
    gwf_ = static_cast<float>(gw_);
    ghf_ = static_cast<float>(gh_);
    x0_ = static_cast<float>(lo.x());
    y0_ = static_cast<float>(lo.y());
    inv_cell_ = static_cast<float>(1.0 / cell_);
    half_diag_ = static_cast<float>(cell_ * std::sqrt(0.5)) * 1.0001f;
    field_.resize(static_cast<std::size_t>(gw_) * gh_);
    // cells x edges: 23 M instructions one cell at a time for a 1 x 0.6 m wall's 40-edge hull, about 4 ms,
    // paid whenever the polygon grows; four cells a step where SSE2 is there.
    std::vector<float> cx(static_cast<std::size_t>(gw_));
    for (int i = 0; i < gw_; ++i) cx[i] = x0_ + static_cast<float>((i + 0.5) * cell_);
    for (int j = 0; j < gh_; ++j) {
      const float cy = y0_ + static_cast<float>((j + 0.5) * cell_);
      float* row = field_.data() + static_cast<std::size_t>(j) * gw_;
      int i = 0;
#if defined(__SSE2__)
      for (; i + 4 <= gw_; i += 4) _mm_storeu_ps(row + i, exact4(_mm_loadu_ps(cx.data() + i), _mm_set1_ps(cy)));
#endif
      for (; i < gw_; ++i) row[i] = exact(cx[i], cy);
    }
    usable_ = true;
#if defined(__SSE2__)
    v_ = {_mm_set1_ps(x0_), _mm_set1_ps(y0_), _mm_set1_ps(inv_cell_), _mm_set1_ps(gwf_), _mm_set1_ps(ghf_),
          _mm_set1_ps(half_diag_)};
#endif
  }
  bool usable() const { return usable_; }
  /// Whether this field was built for `region`'s polygon (it lives in plane coordinates, so the frame the
  /// region is expressed in does not matter) and margin.
  bool builtFor(const WallRegion& region, double max_margin_m) const {
    return region.polygon == polygon_ && max_margin_m == margin_;
  }
  /// Same answer as WallRegion::contains(q, margin).
  bool contains(float x, float y, float margin) const {
    const float fi = (x - x0_) * inv_cell_, fj = (y - y0_) * inv_cell_;
    // One branch for the four bounds (& not &&), against float bounds: no int-to-float conversion per call.
    if ((fi >= 0.0f) & (fj >= 0.0f) & (fi < gwf_) & (fj < ghf_)) {
      const float d = field_[static_cast<std::size_t>(fj) * gw_ + static_cast<std::size_t>(fi)];
      if (d + half_diag_ <= margin) return true;
      if (d - half_diag_ > margin) return false;
    }
    return exact(x, y) <= margin;
  }
#if defined(__SSE2__)
  /// contains() for four points at once, all-ones in the lanes inside; lanes outside `care` may be anything.
  /// The same float operations as contains(), lane by lane, so the same answers.
  __m128 contains4(__m128 x, __m128 y, __m128 margin, __m128 care) const {
    // Broadcast once in the constructor: in the loop, reloading them cost a fifth of its instructions.
    const __m128 fi = _mm_mul_ps(_mm_sub_ps(x, v_.x0), v_.inv_cell);
    const __m128 fj = _mm_mul_ps(_mm_sub_ps(y, v_.y0), v_.inv_cell);
    const __m128 zero = _mm_setzero_ps();
    const __m128 inb = _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(fi, zero), _mm_cmpge_ps(fj, zero)),
                                  _mm_and_ps(_mm_cmplt_ps(fi, v_.gwf), _mm_cmplt_ps(fj, v_.ghf)));
    // Lanes off the grid read cell 0 and are decided exactly below. The cell index in float is exact:
    // the grid has at most 1025 x 1025 cells, far below 2^24.
    const __m128 ci = _mm_cvtepi32_ps(_mm_cvttps_epi32(_mm_and_ps(fi, inb)));
    const __m128 cj = _mm_cvtepi32_ps(_mm_cvttps_epi32(_mm_and_ps(fj, inb)));
    alignas(16) std::int32_t idx[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(idx),
                    _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(cj, v_.gwf), ci)));
    const __m128 dv = _mm_setr_ps(field_[idx[0]], field_[idx[1]], field_[idx[2]], field_[idx[3]]);
    const __m128 hd = v_.half_diag;
    const __m128 in = _mm_and_ps(inb, _mm_cmple_ps(_mm_add_ps(dv, hd), margin));
    const __m128 decided = _mm_or_ps(in, _mm_and_ps(inb, _mm_cmpgt_ps(_mm_sub_ps(dv, hd), margin)));
    if (_mm_movemask_ps(_mm_or_ps(decided, _mm_andnot_ps(care, _mm_castsi128_ps(_mm_set1_epi32(-1))))) == 0xF)
      return in;
    // The thin band around the outline, or off the grid: every edge, for all four lanes.
    return _mm_or_ps(in, _mm_andnot_ps(decided, _mm_cmple_ps(exact4(x, y), margin)));
  }
#endif

 private:
  struct Edge {
    float nx, ny, c;
  };
  float exact(float x, float y) const {
    float d = -1e30f;
    for (const Edge& e : edges_) d = std::max(d, e.nx * x + e.ny * y - e.c);
    return d;
  }
#if defined(__SSE2__)
  /// exact() in four lanes, with the same float operations.
  __m128 exact4(__m128 x, __m128 y) const {
    __m128 d = _mm_set1_ps(-1e30f);
    for (const Edge& e : edges_) {
      const __m128 v = _mm_sub_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(e.nx), x), _mm_mul_ps(_mm_set1_ps(e.ny), y)),
                                  _mm_set1_ps(e.c));
      d = _mm_max_ps(v, d);  // (v > d ? v : d), as std::max(d, v)
    }
    return d;
  }
#endif
  std::vector<Eigen::Vector2d> polygon_;
  double margin_ = 0;
  std::vector<Edge> edges_;
  std::vector<float> field_;
  double cell_ = 1;
  int gw_ = 0, gh_ = 0;
  float gwf_ = 0, ghf_ = 0;
  float x0_ = 0, y0_ = 0, inv_cell_ = 1, half_diag_ = 0;
#if defined(__SSE2__)
  struct {
    __m128 x0, y0, inv_cell, gwf, ghf, half_diag;
  } v_{};
#endif
  bool usable_ = false;
};

// The per-pixel arithmetic of classifyPoints, one row at a time. On x86-64 it runs 4 pixels a step in SSE2,
// the region lookup included (a gather of 4 grid cells): GCC does not vectorise it by itself, since SSE2
// has no shuffle for three interleaved float loads ("shuffle of 3 loads is not supported by target"), and
// the per-pixel loop took 62 instructions a pixel, two thirds of them in the region test. Both paths
// evaluate the same float expressions in the same order, so they give the same labels.
struct RowKernel {
  float nx, ny, nz, d;
  float c4, k2, ps2, max_depth, max_height;
  float e1x, e1y, e1z, o1, e2x, e2y, e2z, o2;
  float m_obst, m_wall;
  const RegionField* field;  ///< null: no region test
#if defined(__SSE2__)
  // Broadcast once per call: in the loop, GCC rebuilt them from the floats every step (a fifth of its
  // instructions), having no registers left to keep them in.
  struct {
    __m128 nx, ny, nz, d, c4, k2, ps2, neg_depth, max_height, e1x, e1y, e1z, o1, e2x, e2y, e2z, o2, m_obst, m_wall;
  } v;
  void broadcast() {
    v = {_mm_set1_ps(nx),  _mm_set1_ps(ny),  _mm_set1_ps(nz),         _mm_set1_ps(d),          _mm_set1_ps(c4),
         _mm_set1_ps(k2),  _mm_set1_ps(ps2), _mm_set1_ps(-max_depth), _mm_set1_ps(max_height), _mm_set1_ps(e1x),
         _mm_set1_ps(e1y), _mm_set1_ps(e1z), _mm_set1_ps(o1),         _mm_set1_ps(e2x),        _mm_set1_ps(e2y),
         _mm_set1_ps(e2z), _mm_set1_ps(o2),  _mm_set1_ps(m_obst),     _mm_set1_ps(m_wall)};
  }
#else
  void broadcast() {}
#endif
};

struct RowCounts {
  std::uint32_t wall = 0, obstacle = 0, other = 0;
};

inline std::uint8_t labelPixel(const RowKernel& c, const float* p) {
  const float x = p[0], y = p[1], z = p[2];
  // z - z is 0 for a finite z and NaN for NaN or infinity (ScanView::valid is isfinite(z)).
  if (!((z - z) == 0.0f)) return kNoReading;
  const float h = ((c.nx * x + c.ny * y) + c.nz * z) + c.d;
  const float z2 = z * z;
  // margin(z)^2 = k^2 (c z^4 + plane_sigma^2), compared squared: no root per pixel.
  const bool obst = (h > 0.0f) & (h * h > c.k2 * (c.c4 * z2 * z2 + c.ps2));
  if ((h < -c.max_depth) | (obst & (h > c.max_height))) return kOther;
  if (c.field) {
    const float q1 = ((c.e1x * x + c.e1y * y) + c.e1z * z) - c.o1;
    const float q2 = ((c.e2x * x + c.e2y * y) + c.e2z * z) - c.o2;
    if (!c.field->usable() || !c.field->contains(q1, q2, obst ? c.m_obst : c.m_wall)) return kOther;
  }
  return obst ? kObstacle : kWall;
}

RowCounts labelRow(const float* pts, int W, const RowKernel& c, std::uint8_t* out) {
  RowCounts n;
  int u = 0;
#if defined(__SSE2__)
  const auto& k = c.v;
  const __m128 zero = _mm_setzero_ps();
  const __m128i one = _mm_set1_epi32(1), two = _mm_set1_epi32(2), three = _mm_set1_epi32(3);
  const bool region = c.field != nullptr, usable = region && c.field->usable();
  __m128i n_wall = _mm_setzero_si128(), n_obst = _mm_setzero_si128(), n_other = _mm_setzero_si128();
  for (; u + 4 <= W; u += 4) {
    // a = x0 y0 z0 x1, b = y1 z1 x2 y2, e = z2 x3 y3 z3  ->  x, y, z of the four pixels.
    const float* p = pts + 3 * u;
    const __m128 a = _mm_loadu_ps(p), b = _mm_loadu_ps(p + 4), e = _mm_loadu_ps(p + 8);
    const __m128 x = _mm_shuffle_ps(a, _mm_shuffle_ps(b, e, _MM_SHUFFLE(1, 0, 3, 2)), _MM_SHUFFLE(3, 0, 3, 0));
    const __m128 y = _mm_shuffle_ps(_mm_shuffle_ps(a, b, _MM_SHUFFLE(0, 0, 1, 1)),
                                    _mm_shuffle_ps(b, e, _MM_SHUFFLE(2, 2, 3, 3)), _MM_SHUFFLE(2, 0, 2, 0));
    const __m128 z = _mm_shuffle_ps(_mm_shuffle_ps(a, b, _MM_SHUFFLE(1, 1, 2, 2)),
                                    _mm_shuffle_ps(e, e, _MM_SHUFFLE(3, 3, 0, 0)), _MM_SHUFFLE(2, 0, 2, 0));
    const __m128 h = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(k.nx, x), _mm_mul_ps(k.ny, y)), _mm_mul_ps(k.nz, z)), k.d);
    const __m128 z2 = _mm_mul_ps(z, z);
    const __m128 thr = _mm_mul_ps(k.k2, _mm_add_ps(_mm_mul_ps(_mm_mul_ps(k.c4, z2), z2), k.ps2));
    const __m128 obst = _mm_and_ps(_mm_cmpgt_ps(h, zero), _mm_cmpgt_ps(_mm_mul_ps(h, h), thr));
    __m128 other = _mm_or_ps(_mm_cmplt_ps(h, k.neg_depth), _mm_and_ps(obst, _mm_cmpgt_ps(h, k.max_height)));
    const __m128 valid = _mm_cmpeq_ps(_mm_sub_ps(z, z), zero);
    if (region) {
      const __m128 care = _mm_andnot_ps(other, valid);  // wall or obstacle so far
      if (!usable) {
        other = _mm_or_ps(other, care);
      } else if (_mm_movemask_ps(care)) {
        const __m128 q1 =
            _mm_sub_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(k.e1x, x), _mm_mul_ps(k.e1y, y)), _mm_mul_ps(k.e1z, z)), k.o1);
        const __m128 q2 =
            _mm_sub_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(k.e2x, x), _mm_mul_ps(k.e2y, y)), _mm_mul_ps(k.e2z, z)), k.o2);
        const __m128 margin = _mm_or_ps(_mm_and_ps(obst, k.m_obst), _mm_andnot_ps(obst, k.m_wall));
        other = _mm_or_ps(other, _mm_andnot_ps(c.field->contains4(q1, q2, margin, care), care));
      }
    }
    // kWall + 1 where obstacle, kOther where other, kNoReading (0) where invalid.
    const __m128i io = _mm_castps_si128(obst), ix = _mm_castps_si128(other);
    __m128i l = _mm_add_epi32(one, _mm_and_si128(io, one));
    l = _mm_or_si128(_mm_andnot_si128(ix, l), _mm_and_si128(ix, three));
    l = _mm_and_si128(l, _mm_castps_si128(valid));
    n_wall = _mm_sub_epi32(n_wall, _mm_cmpeq_epi32(l, one));  // a true lane is -1
    n_obst = _mm_sub_epi32(n_obst, _mm_cmpeq_epi32(l, two));
    n_other = _mm_sub_epi32(n_other, _mm_cmpeq_epi32(l, three));
    const int packed = _mm_cvtsi128_si32(_mm_packus_epi16(_mm_packs_epi32(l, l), l));
    std::memcpy(out + u, &packed, 4);
  }
  alignas(16) std::uint32_t lanes[3][4];
  _mm_store_si128(reinterpret_cast<__m128i*>(lanes[0]), n_wall);
  _mm_store_si128(reinterpret_cast<__m128i*>(lanes[1]), n_obst);
  _mm_store_si128(reinterpret_cast<__m128i*>(lanes[2]), n_other);
  n.wall = lanes[0][0] + lanes[0][1] + lanes[0][2] + lanes[0][3];
  n.obstacle = lanes[1][0] + lanes[1][1] + lanes[1][2] + lanes[1][3];
  n.other = lanes[2][0] + lanes[2][1] + lanes[2][2] + lanes[2][3];
#endif
  for (; u < W; ++u) {
    const std::uint8_t l = labelPixel(c, pts + 3 * u);
    out[u] = l;
    n.wall += l == kWall;
    n.obstacle += l == kObstacle;
    n.other += l == kOther;
  }
  return n;
}

/// A propagated region keeps its polygon from frame to frame (only its frame moves), so its field is reused.
/// Several entries, because several callers on one thread each keep their own polygon (the propagator, a
/// reference pipeline, the evaluator's RANSAC truth): with one entry they rebuilt each other's field on
/// every frame, which doubled the classification time measured by the benchmark.
const RegionField& cachedField(const WallRegion& region, double max_margin_m) {
  struct Entry {
    RegionField field;
    std::uint64_t used = 0;  ///< 0: empty
  };
  thread_local std::array<Entry, 4> cache;
  thread_local std::uint64_t clock = 0;
  Entry* victim = &cache[0];
  for (Entry& e : cache) {
    if (e.used && e.field.builtFor(region, max_margin_m)) {
      e.used = ++clock;
      return e.field;
    }
    if (e.used < victim->used) victim = &e;
  }
  victim->field = RegionField(region, max_margin_m);
  victim->used = ++clock;
  return victim->field;
}

}  // namespace

LabelImage classifyPoints(const ScanView& view, const Plane& plane, const WallRegion* region,
                          const ClassifyParams& p, const DepthNoiseModel& noise, ClassifyStats* stats) {
  if (p.threads < 1) throw ParameterError("ClassifyParams: threads must be >= 1");
  const int W = view.width(), H = view.height();
  LabelImage labels(W, H, 1, kNoReading);
  const Eigen::Vector3f n = plane.normal().cast<float>();
  const float d = static_cast<float>(plane.d());
  // margin(z)^2 = k^2 (sigma(z)^2 + plane_sigma^2), with sigma(z)^2 = c z^4 for the Kinect model (axial
  // noise and disparity quantization both grow like z^2): compared squared, no root per pixel.
  const float c4 = static_cast<float>(noise.sigma(1.0) * noise.sigma(1.0));
  const float k2 = static_cast<float>(p.k_sigma * p.k_sigma), ps2 = static_cast<float>(p.plane_sigma_m * p.plane_sigma_m);
  const float max_depth = static_cast<float>(p.max_wall_depth_m), max_height = static_cast<float>(p.max_obstacle_height_m);
  const double max_margin = std::max(p.wall_region_margin_m, p.obstacle_region_margin_m);
  const RegionField* field = region ? &cachedField(*region, max_margin) : nullptr;
  const float m_obst = static_cast<float>(p.obstacle_region_margin_m), m_wall = static_cast<float>(p.wall_region_margin_m);
  Eigen::Vector3f e1 = Eigen::Vector3f::Zero(), e2 = Eigen::Vector3f::Zero();
  float o1 = 0, o2 = 0;
  if (region) {
    e1 = region->frame.e1.cast<float>();
    e2 = region->frame.e2.cast<float>();
    o1 = static_cast<float>(region->frame.e1.dot(region->frame.origin));
    o2 = static_cast<float>(region->frame.e2.dot(region->frame.origin));
  }
  RowKernel k;
  k.nx = n.x(), k.ny = n.y(), k.nz = n.z(), k.d = d;
  k.c4 = c4, k.k2 = k2, k.ps2 = ps2, k.max_depth = max_depth, k.max_height = max_height;
  k.e1x = e1.x(), k.e1y = e1.y(), k.e1z = e1.z(), k.o1 = o1;
  k.e2x = e2.x(), k.e2y = e2.y(), k.e2z = e2.z(), k.o2 = o2;
  k.m_obst = m_obst, k.m_wall = m_wall;
  k.field = field;
  k.broadcast();
  std::size_t n_wall = 0, n_obst = 0, n_other = 0;
#pragma omp parallel for schedule(static) num_threads(p.threads) if (p.threads > 1) reduction(+ : n_wall, n_obst, n_other)
  for (int v = 0; v < H; ++v) {
    const RowCounts c = labelRow(view.points[static_cast<std::size_t>(v) * W].data(), W, k,
                                 labels.data.data() + static_cast<std::size_t>(v) * W);
    n_wall += c.wall;
    n_obst += c.obstacle;
    n_other += c.other;
  }
  if (p.remove_isolated) {
    // An obstacle pixel with no obstacle among its 8 neighbours (in the labels before this pass) is noise.
    std::vector<std::size_t> isolated;
    for (int v = 0; v < H; ++v) {
      const std::uint8_t* row = labels.data.data() + static_cast<std::size_t>(v) * W;
      // Obstacle pixels are a few percent of a frame: memchr skips the rest at memory speed.
      for (const std::uint8_t* q = row; (q = static_cast<const std::uint8_t*>(std::memchr(q, kObstacle, row + W - q)));
           ++q) {
        const int u = static_cast<int>(q - row);
        bool alone = true;
        for (int dv = -1; dv <= 1 && alone; ++dv)
          for (int du = -1; du <= 1 && alone; ++du)
            if ((du || dv) && u + du >= 0 && u + du < W && v + dv >= 0 && v + dv < H)
              alone = labels.at(u + du, v + dv) != kObstacle;
        if (alone) isolated.push_back(static_cast<std::size_t>(v) * W + u);
      }
    }
    for (std::size_t i : isolated) labels.data[i] = kWall;
    n_obst -= isolated.size();
    n_wall += isolated.size();
  }
  if (stats) {
    stats->wall = n_wall;
    stats->obstacle = n_obst;
    stats->other = n_other;
    stats->invalid = labels.data.size() - n_wall - n_obst - n_other;
  }
  return labels;
}

}  // namespace demoseg
