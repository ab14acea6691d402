#include "demoseg/hri/spot_detector.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>

#include "demoseg/core/error.hpp"

namespace demoseg::hri {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Blob {
  std::vector<int> pixels;  // u + v * width
};

// 8-connected components of the clipped mask. The mask is sparse (a few hundred pixels in a frame), so the
// fill starts only from clipped pixels and the visited flags are cleared afterwards through the blobs.
std::vector<Blob> clippedBlobs(const RgbImage& img, int level, std::vector<std::uint8_t>& state, int max_area) {
  const int w = img.width, h = img.height;
  state.assign(static_cast<std::size_t>(w) * h, 0);
  const std::uint8_t* d = img.data.data();
  std::vector<Blob> blobs;
  std::vector<int> stack;
  for (int i = 0, n = w * h; i < n; ++i) {
    const std::uint8_t* px = d + 3 * i;
    if (px[0] < level || px[1] < level || px[2] < level || state[i]) continue;
    Blob b;
    stack.assign(1, i);
    state[i] = 1;
    while (!stack.empty()) {
      const int j = stack.back();
      stack.pop_back();
      if (static_cast<int>(b.pixels.size()) <= max_area) b.pixels.push_back(j);  // larger ones are rejected anyway
      const int u = j % w, v = j / w;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int uu = u + du, vv = v + dv;
          if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
          const int k = vv * w + uu;
          if (state[k]) continue;
          const std::uint8_t* q = d + 3 * k;
          if (q[0] < level || q[1] < level || q[2] < level) continue;
          state[k] = 1;
          stack.push_back(k);
        }
      }
    }
    blobs.push_back(std::move(b));
  }
  return blobs;
}

// Mean colour over the annulus r_in <= r < r_out around c, skipping clipped pixels (they carry no colour).
// With `median`, the per-channel median instead (the background: robust to an edge crossing it).
bool annulusColour(const RgbImage& img, const Eigen::Vector2d& c, double r_in, double r_out, int level, bool median,
                   Eigen::Vector3d* out) {
  const int u0 = std::max(0, static_cast<int>(std::floor(c.x() - r_out)));
  const int u1 = std::min(img.width - 1, static_cast<int>(std::ceil(c.x() + r_out)));
  const int v0 = std::max(0, static_cast<int>(std::floor(c.y() - r_out)));
  const int v1 = std::min(img.height - 1, static_cast<int>(std::ceil(c.y() + r_out)));
  std::vector<int> ch[3];
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const double r = std::hypot(u - c.x(), v - c.y());
      if (r < r_in || r >= r_out) continue;
      const std::uint8_t* px = &img.data[img.index(u, v)];
      if (px[0] >= level && px[1] >= level && px[2] >= level) continue;
      for (int k = 0; k < 3; ++k) {
        sum[k] += px[k];
        if (median) ch[k].push_back(px[k]);
      }
      ++n;
    }
  }
  if (n < 4) return false;
  if (!median) {
    *out = sum / n;
    return true;
  }
  for (int k = 0; k < 3; ++k) {
    auto mid = ch[k].begin() + ch[k].size() / 2;
    std::nth_element(ch[k].begin(), mid, ch[k].end());
    (*out)[k] = *mid;
  }
  return true;
}

}  // namespace

const char* toString(PointerColour c) { return c == PointerColour::Red ? "red" : "green"; }

void SpotParams::validate() const {
  auto bad = [](const std::string& what) { throw ParameterError("hri::SpotParams: " + what); };
  if (core_min_level < 1 || core_min_level > 255) bad("core_min_level must be in 1..255");
  if (min_area_px < 1 || max_area_px < min_area_px) bad("need 1 <= min_area_px <= max_area_px");
  if (!(min_axis_ratio >= 0 && min_axis_ratio <= 1)) bad("min_axis_ratio must be in 0..1");
  if (!(min_fill >= 0 && min_fill <= 1.5)) bad("min_fill must be in 0..1.5");
  if (!(halo_min_gain > 0) || !(halo_dominance >= 1)) bad("halo_min_gain must be > 0 and halo_dominance >= 1");
  if (!accept_red && !accept_green) bad("accept_red or accept_green must be set");
}

SpotDetection detectSpots(const RgbImage& rgb, const SpotParams& p) {
  p.validate();
  if (rgb.channels != 3 || rgb.width <= 0 || rgb.height <= 0 ||
      rgb.data.size() != static_cast<std::size_t>(rgb.width) * rgb.height * 3) {
    throw ParameterError("hri::detectSpots: expected a 3-channel RGB image, got " + std::to_string(rgb.channels) +
                         " channel(s)");
  }
  SpotDetection out;
  thread_local std::vector<std::uint8_t> state;
  const auto blobs = clippedBlobs(rgb, p.core_min_level, state, p.max_area_px);
  out.blobs = static_cast<int>(blobs.size());
  for (const Blob& b : blobs) {
    const int area = static_cast<int>(b.pixels.size());
    if (area < p.min_area_px || area > p.max_area_px) {
      ++out.rejected_area;
      continue;
    }
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (int j : b.pixels) mean += Eigen::Vector2d(j % rgb.width, j / rgb.width);
    mean /= area;
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (int j : b.pixels) {
      const Eigen::Vector2d d = Eigen::Vector2d(j % rgb.width, j / rgb.width) - mean;
      cov += d * d.transpose();
    }
    // Each pixel is a unit square: its own second moment is 1/12 per axis.
    cov = cov / area + Eigen::Matrix2d::Identity() / 12.0;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
    const double l0 = std::max(es.eigenvalues()[0], 1e-9), l1 = std::max(es.eigenvalues()[1], 1e-9);
    SpotCandidate c;
    c.pixel = mean;
    c.area_px = area;
    c.axis_ratio = std::sqrt(l0 / l1);
    c.fill = area / (4.0 * kPi * std::sqrt(l0 * l1));
    if (area >= p.shape_min_area_px && (c.axis_ratio < p.min_axis_ratio || c.fill < p.min_fill)) {
      ++out.rejected_shape;
      continue;
    }
    // The ring just outside the core holds the laser's scattered light; the background is sampled beyond the
    // halo, whose extent scales with the core (both grow with the spot's size on the wall).
    const double rc = std::sqrt(area / kPi) + 0.5;
    Eigen::Vector3d ring, bg;
    if (!annulusColour(rgb, mean, rc + 0.5, 1.5 * rc + 2.5, p.core_min_level, false, &ring) ||
        !annulusColour(rgb, mean, 2.0 * rc + 7.0, 2.0 * rc + 10.0, p.core_min_level, true, &bg)) {
      ++out.rejected_halo;
      continue;
    }
    c.halo_gain = (ring - bg).cwiseMax(0.0);
    const Eigen::Vector3d& g = c.halo_gain;
    // The laser's channel must gain clearly more than the others, absolutely (the ring may sit on another
    // surface than the background annulus: a spot on a narrow tube has the wall around it, and the tube's and
    // the wall's colours differ in every channel) and relatively (white light adds to all channels alike).
    auto dominant = [&](int c) {
      const double other = std::max(g[(c + 1) % 3], g[(c + 2) % 3]);
      return g[c] - other >= p.halo_min_gain && g[c] >= p.halo_dominance * other;
    };
    const bool red = p.accept_red && dominant(0);
    const bool green = p.accept_green && dominant(1);
    if (!red && !green) {
      ++out.rejected_halo;
      continue;
    }
    c.colour = red ? PointerColour::Red : PointerColour::Green;
    out.spots.push_back(c);
  }
  return out;
}

}  // namespace demoseg::hri
