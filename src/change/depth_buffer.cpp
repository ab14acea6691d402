#include "depth_buffer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace demoseg::change::detail {
namespace {
bool finite(const Eigen::Vector3f& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }
}  // namespace

DepthBuffer::DepthBuffer(const Scan& scan) {
  if (scan.height > 1 && fitPinhole(scan)) {
    organized_ = true;
    width_ = scan.width;
    height_ = scan.height;
  } else {
    zbuffer(scan);
  }
  for (float d : depth_)
    if (d > 0.0f && (min_depth_ == 0.0f || d < min_depth_)) min_depth_ = d;
}

// Recovers fx, cx (and fy, cy) from u = fx * x/z + cx by least squares over the finite points; accepts the
// fit only if it reproduces every pixel within 0.5 px, i.e. the scan really is a pinhole depth image in its
// sensor frame (a cloud that was transformed after capture is not, and goes to the z-buffer instead). The
// fit uses every 4th row and column (a pinhole image fits exactly, and every pixel is checked anyway), the
// check fills the depth image as it goes: one pass over the frame instead of three.
bool DepthBuffer::fitPinhole(const Scan& scan) {
  double n = 0, sa = 0, saa = 0, su = 0, sau = 0, sb = 0, sbb = 0, sv = 0, sbv = 0;
  for (int step : {4, 1}) {
    n = sa = saa = su = sau = sb = sbb = sv = sbv = 0;
    for (int v = 0; v < scan.height; v += step)
      for (int u = 0; u < scan.width; u += step) {
        const auto& p = scan.points[static_cast<std::size_t>(v) * scan.width + u];
        if (!finite(p) || !(p.z() > 0.0f)) continue;
        const double a = p.x() / p.z(), b = p.y() / p.z();
        n += 1;
        sa += a, saa += a * a, su += u, sau += a * u;
        sb += b, sbb += b * b, sv += v, sbv += b * v;
      }
    if (n >= 100) break;  // a sparse frame is fitted from all its points
  }
  const double da = n * saa - sa * sa, db = n * sbb - sb * sb;
  if (n < 3 || da <= 0 || db <= 0) return false;
  const double fx = (n * sau - sa * su) / da, cx = (su - fx * sa) / n;
  const double fy = (n * sbv - sb * sv) / db, cy = (sv - fy * sb) / n;
  if (!(fx > 0) || !(fy > 0)) return false;
  depth_.assign(scan.points.size(), 0.0f);
  index_.assign(scan.points.size(), -1);
  // In float: |fx x| < 2^11 px for any Kinect point, so the rounding (< 1e-3 px) is far below the 0.5 px
  // test, and the pass costs half the double version's instructions (callgrind: 15 % of a whole diff).
  const float fxf = static_cast<float>(fx), fyf = static_cast<float>(fy);
  const float cxf = static_cast<float>(cx), cyf = static_cast<float>(cy);
  for (int v = 0; v < scan.height; ++v) {
    const float cy_v = cyf - static_cast<float>(v);
    const std::size_t row = static_cast<std::size_t>(v) * scan.width;
    for (int u = 0; u < scan.width; ++u) {
      const std::size_t i = row + u;
      const auto& p = scan.points[i];
      const float z = p.z();
      // One test for all three coordinates: the sum is finite only if each is (or it overflows: such a
      // point is no Kinect reading either).
      if (!(z > 0.0f) || !std::isfinite(p.x() + p.y() + z)) continue;
      // |fx x/z + cx - u| > 0.5 without a division per pixel (z > 0).
      if (std::abs(fxf * p.x() + (cxf - static_cast<float>(u)) * z) > 0.5f * z ||
          std::abs(fyf * p.y() + cy_v * z) > 0.5f * z)
        return false;
      depth_[i] = z;
      index_[i] = static_cast<std::int32_t>(i);
    }
  }
  fx_ = static_cast<float>(fx), fy_ = static_cast<float>(fy), cx_ = static_cast<float>(cx), cy_ = static_cast<float>(cy);
  return true;
}

// Unorganized scan: a pinhole z-buffer whose pixel pitch is the points' mean angular spacing over their
// bounding box, keeping the nearest point per pixel. A coarser pitch lets the near side of every depth edge
// win whole pixels (measured: -6 % area on a brick at 0.7x); empty pixels are merely unobserved.
void DepthBuffer::zbuffer(const Scan& scan) {
  double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
  std::size_t n = 0;
  for (const auto& p : scan.points) {
    if (!finite(p) || !(p.z() > 0.0f)) continue;
    const double a = p.x() / p.z(), b = p.y() / p.z();
    amin = std::min(amin, a), amax = std::max(amax, a), bmin = std::min(bmin, b), bmax = std::max(bmax, b);
    ++n;
  }
  constexpr int kMaxSide = 4096;  // pixels; bounds memory for pathological inputs
  if (n == 0) {
    width_ = height_ = 1;
    fx_ = fy_ = 1.0f;
    depth_.assign(1, 0.0f);
    index_.assign(1, -1);
    return;
  }
  const double span_a = std::max(amax - amin, 1e-6), span_b = std::max(bmax - bmin, 1e-6);
  double f = std::sqrt(static_cast<double>(n) / (span_a * span_b));
  f = std::min({f, kMaxSide / span_a, kMaxSide / span_b});
  fx_ = fy_ = static_cast<float>(f);
  cx_ = static_cast<float>(-amin * f);
  cy_ = static_cast<float>(-bmin * f);
  width_ = static_cast<int>(std::ceil(span_a * f)) + 1;
  height_ = static_cast<int>(std::ceil(span_b * f)) + 1;
  depth_.assign(static_cast<std::size_t>(width_) * height_, 0.0f);
  index_.assign(depth_.size(), -1);
  for (std::size_t i = 0; i < scan.points.size(); ++i) {
    const auto& p = scan.points[i];
    if (!finite(p) || !(p.z() > 0.0f)) continue;
    const int px = pixelOf(p);
    if (px < 0) continue;
    float& d = depth_[static_cast<std::size_t>(px)];
    if (d == 0.0f || p.z() < d) {
      d = p.z();
      index_[static_cast<std::size_t>(px)] = static_cast<std::int32_t>(i);
    }
  }
}

}  // namespace demoseg::change::detail
