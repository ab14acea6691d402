// The labelling kernel (SSE2 on x86-64, scalar elsewhere and for the row's tail) against its definition,
// evaluated here in double precision: WallRegion::contains() and obstacleMargin(), pixel by pixel.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "demoseg/segmentation/classify.hpp"

using namespace demoseg;

namespace {

struct Reference {
  std::uint8_t label;
  bool near_threshold;  ///< within float round-off of a decision boundary: either answer is right
};

// Every threshold the label depends on, and how far the pixel is from it.
Reference referenceLabel(const Eigen::Vector3f& pf, const Plane& plane, const WallRegion& region, const ClassifyParams& p,
                         const DepthNoiseModel& noise) {
  // Float round-off of the kernel's sums at a few metres is ~1e-6 m; 2e-5 m leaves a wide margin and still
  // excludes only a sliver of the pixels (checked below).
  constexpr double tol = 2e-5;
  if (!std::isfinite(pf.z())) return {kNoReading, false};
  const Eigen::Vector3d x = pf.cast<double>();
  const double h = plane.signedDistance(x), margin = obstacleMargin(x.z(), p, noise);
  bool near = std::abs(h + p.max_wall_depth_m) < tol || std::abs(h - margin) < tol ||
              std::abs(h - p.max_obstacle_height_m) < tol;
  std::uint8_t l = kWall;
  if (h < -p.max_wall_depth_m)
    l = kOther;
  else if (h > margin)
    l = h > p.max_obstacle_height_m ? kOther : kObstacle;
  if (l != kOther) {
    const Eigen::Vector2d q = region.frame.to2d(x);
    const double m = l == kObstacle ? p.obstacle_region_margin_m : p.wall_region_margin_m;
    // Distance outside the polygon's edge lines (positive outside), the quantity contains() compares.
    double out = -1e30;
    for (std::size_t i = 0; i < region.polygon.size(); ++i) {
      const Eigen::Vector2d a = region.polygon[i], e = region.polygon[(i + 1) % region.polygon.size()] - a;
      out = std::max(out, -(e.x() * (q.y() - a.y()) - e.y() * (q.x() - a.x())) / e.norm());
    }
    near = near || std::abs(out - m) < tol;
    if (!region.contains(q, m)) l = kOther;
  }
  return {l, near};
}

}  // namespace

TEST_CASE("the labels equal the definition's, pixel by pixel, on every branch and on a row that is not 4-aligned",
          "[segmentation][classify]") {
  // 643 columns: the SSE2 kernel takes 4 pixels a step, so each row ends with a 3-pixel scalar tail.
  CameraIntrinsics cam;
  cam.width = 643;
  cam.height = 97;
  cam.cx = 321;
  cam.cy = 48;
  ScanView view;
  view.camera = cam;
  view.points.resize(static_cast<std::size_t>(cam.width) * cam.height);
  // A wall 1.6 m away, turned 20 degrees about the vertical; its region a pentagon smaller than the view.
  const Eigen::Vector3d nrm = Eigen::Vector3d(std::sin(0.35), 0.1, -std::cos(0.35)).normalized();
  const Plane wall = Plane(nrm, -nrm.dot(Eigen::Vector3d(0, 0, 1.6))).orientedToward(Eigen::Vector3d::Zero());
  WallRegion region;
  region.frame.origin = wall.project(Eigen::Vector3d(0, 0, 1.6));
  region.frame.e1 = wall.normal().cross(Eigen::Vector3d::UnitY()).normalized();
  region.frame.e2 = wall.normal().cross(region.frame.e1).normalized();
  region.polygon = {{-0.5, -0.3}, {0.45, -0.35}, {0.6, 0.1}, {0.1, 0.32}, {-0.55, 0.2}};
  REQUIRE(region.area() > 0.3);

  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const float inf = std::numeric_limits<float>::infinity();
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      // A point on the wall under each pixel's ray, then pushed off it: behind (room), near the obstacle
      // margin on both sides, far in front (beyond the obstacle height), and holes.
      const Eigen::Vector3d ray((u - cam.cx) / cam.fx * 1.3, (v - cam.cy) / cam.fy * 1.3, 1.0);
      const double t = -wall.d() / wall.normal().dot(ray);
      Eigen::Vector3d x = t * ray;
      const double margin = obstacleMargin(x.z(), ClassifyParams{}, DepthNoiseModel{});
      const double r = uni(rng);
      double off;
      if (r < 0.3)
        off = margin * (2 * uni(rng) - 1);  // both sides of the wall, inside the margin
      else if (r < 0.5)
        off = margin * (0.9 + 0.2 * uni(rng));  // straddling the margin
      else if (r < 0.65)
        off = 0.02 + 0.6 * uni(rng);  // obstacles, and things beyond the obstacle height
      else if (r < 0.8)
        off = -0.6 * uni(rng);  // the wall's back, and the room behind it
      else
        off = 0.0;
      x += off * wall.normal();
      Eigen::Vector3f& p = view.points[static_cast<std::size_t>(v) * cam.width + u];
      p = x.cast<float>();
      if (r > 0.97) p = ScanView::nanPoint();
      if (r > 0.995) p.z() = (u & 1) ? inf : -inf;
    }

  ClassifyParams cp;
  cp.remove_isolated = false;  // the pass after the kernel; compared with its own rule below
  ClassifyStats stats;
  const LabelImage labels = classifyPoints(view, wall, &region, cp, DepthNoiseModel{}, &stats);
  std::size_t near = 0, differ = 0, count[4] = {0, 0, 0, 0};
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const auto i = static_cast<std::size_t>(v) * cam.width + u;
      const Reference ref = referenceLabel(view.points[i], wall, region, cp, DepthNoiseModel{});
      ++count[ref.label];
      if (ref.near_threshold) {
        ++near;
        continue;
      }
      if (labels.data[i] != ref.label) {
        ++differ;
        if (differ <= 5) FAIL_CHECK("pixel (" << u << ", " << v << "): " << int(labels.data[i]) << " vs " << int(ref.label));
      }
    }
  CHECK(differ == 0);
  // A fifth of the pixels straddle the obstacle margin (+-10 %, ~3 mm wide), so ~0.3 % fall within tol of it.
  CHECK(near < labels.data.size() / 100);
  // Every label occurs in numbers, so every branch was exercised.
  for (int l = 0; l < 4; ++l) CHECK(count[l] > 500);
  CHECK(stats.wall + stats.obstacle + stats.other + stats.invalid == labels.data.size());
  CHECK(static_cast<double>(stats.obstacle) == Approx(static_cast<double>(count[kObstacle])).margin(near));

  // The isolated-obstacle pass: an obstacle pixel with no obstacle neighbour becomes wall, nothing else moves.
  cp.remove_isolated = true;
  const LabelImage cleaned = classifyPoints(view, wall, &region, cp, DepthNoiseModel{});
  std::size_t removed = 0;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const std::uint8_t before = labels.at(u, v), after = cleaned.at(u, v);
      if (before == after) continue;
      REQUIRE(before == kObstacle);
      REQUIRE(after == kWall);
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du)
          if ((du || dv) && u + du >= 0 && u + du < cam.width && v + dv >= 0 && v + dv < cam.height)
            REQUIRE(labels.at(u + du, v + dv) != kObstacle);
      ++removed;
    }
  CHECK(removed > 0);
}
