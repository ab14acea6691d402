#include <algorithm>
#include <cmath>
#include <vector>

#include "demoseg/core/error.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/sim/simulate.hpp"

namespace demoseg::sim {
namespace {

// Depth false colour between z0 and z1: near = warm, far = cool, a piecewise-linear approximation of the
// "turbo" map.
std::array<std::uint8_t, 3> depthColour(double z_m, double z0, double z1) {
  static const double stops[][3] = {{122, 4, 3}, {249, 117, 29}, {164, 252, 60}, {40, 188, 235}, {48, 18, 59}};
  const double s = std::clamp((z_m - z0) / (z1 - z0), 0.0, 1.0) * 4.0;
  const int i = std::min(3, static_cast<int>(s));
  const double f = s - i;
  std::array<std::uint8_t, 3> c{};
  for (int k = 0; k < 3; ++k) c[k] = static_cast<std::uint8_t>(std::lround(stops[i][k] * (1 - f) + stops[i + 1][k] * f));
  return c;
}

std::array<std::uint8_t, 3> labelColour(std::uint8_t l) {
  switch (l) {
    case kWall: return {205, 130, 60};
    case kObstacle: return {40, 150, 230};
    case kOther: return {150, 150, 150};
    default: return {0, 0, 0};
  }
}

}  // namespace

RgbImage previewMosaic(const std::string& folder, const std::vector<int>& frames) {
  const auto ds = io::Dataset::open(folder);
  const int tw = ds.camera().width / 2, th = ds.camera().height / 2;
  RgbImage out(tw * static_cast<int>(frames.size()), th * 3, 3, 0);
  std::vector<DepthImage> depths;
  std::vector<std::uint16_t> valid;
  for (int k : frames) {
    if (k < 0 || static_cast<std::size_t>(k) >= ds.size()) {
      throw ParameterError(folder + ": preview frame " + std::to_string(k) + " does not exist");
    }
    depths.push_back(ds.depth(k));
    for (std::uint16_t r : depths.back().data) {
      if (r) valid.push_back(r);
    }
  }
  // Colour range from the 2nd to the 98th percentile of the readings shown: an excavation's centimetres and
  // the mock-up's room behind the wall both stay visible.
  double z0 = 0.5, z1 = 4.0;
  if (valid.size() > 100) {
    std::sort(valid.begin(), valid.end());
    z0 = valid[valid.size() / 50] / ds.camera().depth_scale;
    z1 = std::max(z0 + 0.05, valid[valid.size() - 1 - valid.size() / 50] / ds.camera().depth_scale);
  }
  for (std::size_t c = 0; c < frames.size(); ++c) {
    const int k = frames[c];
    const DepthImage& d = depths[c];
    const auto rgb = ds.rgb(k);
    const auto lab = ds.labels(k);
    for (int v = 0; v < th; ++v)
      for (int u = 0; u < tw; ++u) {
        const int ox = static_cast<int>(c) * tw + u;
        for (int ch = 0; ch < 3; ++ch) {
          int sum = 0;
          if (rgb) {
            for (int dv = 0; dv < 2; ++dv)
              for (int du = 0; du < 2; ++du) sum += rgb->at(2 * u + du, 2 * v + dv, ch);
          }
          out.at(ox, v, ch) = static_cast<std::uint8_t>(sum / 4);
        }
        // Nearest sample (not an average) so that missing readings stay visible as black.
        const std::uint16_t raw = d.at(2 * u, 2 * v);
        const auto dc = raw ? depthColour(raw / ds.camera().depth_scale, z0, z1) : std::array<std::uint8_t, 3>{0, 0, 0};
        const auto lc = lab ? labelColour(lab->at(2 * u, 2 * v)) : std::array<std::uint8_t, 3>{0, 0, 0};
        for (int ch = 0; ch < 3; ++ch) {
          out.at(ox, th + v, ch) = dc[ch];
          out.at(ox, 2 * th + v, ch) = lc[ch];
        }
      }
  }
  return out;
}

}  // namespace demoseg::sim
