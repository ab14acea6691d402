#include "demoseg/hri/spot_point.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "demoseg/core/error.hpp"
#include "demoseg/hri/wall.hpp"

namespace demoseg::hri {

const char* toString(SpotPointStatus s) {
  switch (s) {
    case SpotPointStatus::Ok: return "ok";
    case SpotPointStatus::NoDepth: return "no_depth";
    case SpotPointStatus::OutOfRange: return "out_of_range";
  }
  return "?";
}

void SpotPointParams::validate() const {
  auto bad = [](const std::string& what) { throw ParameterError("hri::SpotPointParams: " + what); };
  if (!(window_radius_m > 0)) bad("window_radius_m must be > 0");
  if (min_window_px < 1 || max_window_px < min_window_px) bad("need 1 <= min_window_px <= max_window_px");
  if (!(min_valid_fraction > 0 && min_valid_fraction <= 1)) bad("min_valid_fraction must be in (0, 1]");
  if (!(min_range_m > 0 && max_range_m > min_range_m)) bad("need 0 < min_range_m < max_range_m");
  if (!(surface_band_m > 0)) bad("surface_band_m must be > 0");
}

SpotPoint spotPoint(const Eigen::Vector2d& pixel, const DepthImage& depth, const CameraIntrinsics& cam,
                    const SpotPointParams& p) {
  SpotPoint out;
  const int uc = static_cast<int>(std::lround(pixel.x())), vc = static_cast<int>(std::lround(pixel.y()));
  if (uc < 0 || vc < 0 || uc >= depth.width || vc >= depth.height) return out;
  const double inv_scale = 1.0 / cam.depth_scale;
  auto z_at = [&](int u, int v) { return depth.at(u, v) * inv_scale; };
  // The central depth: the median of the readings within two pixels (the spot's own pixel may have none).
  std::vector<double> centre;
  for (int v = vc - 2; v <= vc + 2; ++v)
    for (int u = uc - 2; u <= uc + 2; ++u)
      if (u >= 0 && v >= 0 && u < depth.width && v < depth.height && depth.at(u, v) > 0) centre.push_back(z_at(u, v));
  if (centre.size() < 3) return out;  // NoDepth: the surface under the spot was not measured
  std::nth_element(centre.begin(), centre.begin() + centre.size() / 2, centre.end());
  const double z0 = centre[centre.size() / 2];
  // The Kinect's own range: a surface outside it has no trustworthy reading even if one is present.
  const double sigma_z = 1.425e-3 * z0 * z0;
  const double band = p.surface_band_m + 4.0 * sigma_z;
  const int r = std::clamp(static_cast<int>(std::lround(p.window_radius_m * cam.fx / z0)), p.min_window_px,
                           p.max_window_px);
  std::vector<Eigen::Vector3d> pts;
  int window = 0;
  for (int v = vc - r; v <= vc + r; ++v) {
    for (int u = uc - r; u <= uc + r; ++u) {
      if ((u - uc) * (u - uc) + (v - vc) * (v - vc) > r * r) continue;
      ++window;
      if (u < 0 || v < 0 || u >= depth.width || v >= depth.height || depth.at(u, v) == 0) continue;
      const double z = z_at(u, v);
      if (std::abs(z - z0) > band) continue;
      pts.emplace_back((u - cam.cx) * z / cam.fx, (v - cam.cy) * z / cam.fy, z);
    }
  }
  if (pts.size() < static_cast<std::size_t>(std::max(6.0, p.min_valid_fraction * window))) return out;
  const Eigen::Vector3d ray((pixel.x() - cam.cx) / cam.fx, (pixel.y() - cam.cy) / cam.fy, 1.0);
  double rms = 0;
  auto plane = fitPlane(pts, &rms);
  // Refit without the readings beyond 3 sigma of the first fit (a corner, a crack).
  if (plane) {
    const double cut = std::max(3.0 * rms, 1.5 * sigma_z);
    std::vector<Eigen::Vector3d> kept;
    for (const auto& q : pts)
      if (std::abs(plane->signedDistance(q)) <= cut) kept.push_back(q);
    if (kept.size() >= 6 && kept.size() < pts.size()) {
      pts.swap(kept);
      plane = fitPlane(pts, &rms);
    }
  }
  Eigen::Vector3d point = z0 * ray;
  if (plane && std::abs(plane->normal().dot(ray.normalized())) > 0.2) {
    const double t = -plane->d() / plane->normal().dot(ray);
    // The intersection must stay on the patch (a plane nearly along the ray could throw it far away).
    if (t > 0 && std::abs(t - z0) <= band) point = t * ray;
    out.normal = plane->normal();
  }
  out.readings = static_cast<int>(pts.size());
  out.rms_m = rms;
  out.point = point;
  out.status = point.z() < p.min_range_m || point.z() > p.max_range_m ? SpotPointStatus::OutOfRange
                                                                        : SpotPointStatus::Ok;
  return out;
}

}  // namespace demoseg::hri
