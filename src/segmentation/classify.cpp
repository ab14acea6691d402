#include "demoseg/segmentation/classify.hpp"

#include <cmath>

namespace demoseg {

double obstacleMargin(double z, const ClassifyParams& p, const DepthNoiseModel& noise) {
  const double s = noise.sigma(z);
  return p.k_sigma * std::sqrt(s * s + p.plane_sigma_m * p.plane_sigma_m);
}

LabelImage classifyPoints(const ScanView& view, const Plane& plane, const WallRegion* region,
                          const ClassifyParams& p, const DepthNoiseModel& noise, ClassifyStats* stats) {
  const int W = view.width(), H = view.height();
  LabelImage labels(W, H, 1, kNoReading);
  const Eigen::Vector3f n = plane.normal().cast<float>();
  const float d = static_cast<float>(plane.d());
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const Eigen::Vector3f& x = view.points[i];
      if (!ScanView::valid(x)) continue;
      const float h = n.dot(x) + d;
      std::uint8_t l = kWall;
      if (h < -p.max_wall_depth_m) {
        l = kOther;
      } else if (h > obstacleMargin(x.z(), p, noise)) {
        l = kObstacle;
        if (h > p.max_obstacle_height_m) l = kOther;
      }
      if (l != kOther && region) {
        const double margin = l == kObstacle ? p.obstacle_region_margin_m : p.wall_region_margin_m;
        if (!region->contains(region->frame.to2d(x.cast<double>()), margin)) l = kOther;
      }
      labels.data[i] = l;
    }
  if (p.remove_isolated) {
    const LabelImage before = labels;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        if (before.at(u, v) != kObstacle) continue;
        int neighbours = 0;
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) {
            if ((du || dv) && u + du >= 0 && u + du < W && v + dv >= 0 && v + dv < H)
              neighbours += before.at(u + du, v + dv) == kObstacle;
          }
        if (neighbours == 0) labels.at(u, v) = kWall;
      }
  }
  if (stats) {
    *stats = {};
    for (std::uint8_t l : labels.data) {
      if (l == kWall) ++stats->wall;
      else if (l == kObstacle) ++stats->obstacle;
      else if (l == kOther) ++stats->other;
      else ++stats->invalid;
    }
  }
  return labels;
}

}  // namespace demoseg
