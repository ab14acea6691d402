#include "demoseg/sim/kinect.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "demoseg/core/error.hpp"

namespace demoseg::sim {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
// Shadow rays start this far off the surface (metres) so that they do not re-hit it through rounding.
constexpr double kSurfaceOffset_m = 1e-5;

// Lambertian shading under one diffuse ceiling light (up, slightly right, toward the robot) plus ambient.
// Flat faces get one colour each, which keeps the RGB PNGs small and is all a registered RGB image needs.
const Eigen::Vector3d kToLight = Eigen::Vector3d(0.3, -1.0, -0.6).normalized();
constexpr double kAmbient = 0.35;
constexpr double kDiffuse = 0.65;

struct PixelGeometry {
  bool hit = false;
  bool measurable = false;  // in range, lit by the projector, not beyond the grazing limit
  double z = 0;             // true z in the camera frame, m
  double grazing = 0;       // probability of losing the reading to the incidence angle, 0..1
  Label label = kNoReading;
};

}  // namespace

void KinectParams::validate() const {
  camera.validate("sim::KinectParams");
  const auto fail = [](const std::string& why) { throw ParameterError("sim::KinectParams: " + why); };
  if (!(baseline_m > 0)) fail("baseline_m must be > 0");
  if (!(min_range_m > 0 && max_range_m > min_range_m)) fail("need 0 < min_range_m < max_range_m");
  if (!(sigma_coeff_per_m >= 0)) fail("sigma_coeff_per_m must be >= 0");
  if (!(disparity_step_px >= 0)) fail("disparity_step_px must be >= 0");
  if (!(grazing_start_deg > 0 && grazing_limit_deg >= grazing_start_deg && grazing_limit_deg <= 90)) {
    fail("need 0 < grazing_start_deg <= grazing_limit_deg <= 90");
  }
  if (!(edge_disparity_px > 0)) fail("edge_disparity_px must be > 0");
  if (!(edge_dropout >= 0 && edge_dropout <= 1 && random_dropout >= 0 && random_dropout <= 1)) {
    fail("dropout probabilities must be in [0, 1]");
  }
}

RenderedFrame renderKinect(const Scene& scene, const Pose& T_world_camera, const KinectParams& p, Rng& rng) {
  p.validate();
  const CameraIntrinsics& cam = p.camera;
  const int W = cam.width, H = cam.height;
  const double fb = cam.fx * p.baseline_m;  // disparity (px) x depth (m)
  const Eigen::Matrix3d R = T_world_camera.linear();
  const Eigen::Vector3d C = T_world_camera.translation();
  const Eigen::Vector3d projector = T_world_camera * Eigen::Vector3d(p.baseline_m, 0, 0);
  const double cos_start = std::cos(p.grazing_start_deg * kDegToRad);
  const double cos_limit = std::cos(p.grazing_limit_deg * kDegToRad);

  RenderedFrame out;
  out.depth = DepthImage(W, H, 1, 0);
  out.rgb = RgbImage(W, H, 3, 0);
  out.labels = LabelImage(W, H, 1, kNoReading);
  out.true_z = Image<float>(W, H, 1, 0.0f);
  std::vector<PixelGeometry> geo(static_cast<std::size_t>(W) * H);

  // Pass 1, pure geometry: first surface, projector visibility, incidence, shading.
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3d dc = Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0).normalized();
      const Ray ray{C, R * dc};
      Hit hit;
      if (!scene.intersect(ray, 0.0, 50.0, &hit)) continue;
      PixelGeometry& g = geo[static_cast<std::size_t>(v) * W + u];
      g.hit = true;
      g.z = hit.t * dc.z();
      g.label = hit.label;
      out.true_z.at(u, v) = static_cast<float>(g.z);
      const double shade = kAmbient + kDiffuse * std::max(0.0, hit.normal.dot(kToLight));
      for (int c = 0; c < 3; ++c) {
        out.rgb.at(u, v, c) = static_cast<std::uint8_t>(std::lround(std::min(255.0, hit.albedo[c] * shade)));
      }
      if (g.z < p.min_range_m || g.z > p.max_range_m) continue;
      const Eigen::Vector3d P = ray.origin + hit.t * ray.dir;
      const Eigen::Vector3d toProj = projector - P;
      const double distProj = toProj.norm();
      const Eigen::Vector3d l = toProj / distProj;
      const double cos_cam = -hit.normal.dot(ray.dir);
      const double cos_proj = hit.normal.dot(l);
      // The pattern must reach the surface (projector shadow) and the camera must see it at a usable angle.
      const double cos_worst = std::min(cos_cam, cos_proj);
      if (cos_worst <= cos_limit) continue;
      const Ray shadow{P + kSurfaceOffset_m * hit.normal, l};
      if (scene.occluded(shadow, 0.0, distProj - kSurfaceOffset_m)) continue;
      g.measurable = true;
      if (cos_worst < cos_start) {
        const double angle = std::acos(cos_worst) / kDegToRad;
        g.grazing = (angle - p.grazing_start_deg) / (p.grazing_limit_deg - p.grazing_start_deg);
      }
    }
  }

  // Pass 2, the sensor: edge and random dropouts, disparity noise and quantization. Every pixel with a
  // surface draws the same four numbers whatever happens to it, so the random stream never depends on
  // geometry details elsewhere in the image.
  const double sigma_d = p.disparityNoisePx();
  const auto disparity = [&](int u, int v) {
    const PixelGeometry& g = geo[static_cast<std::size_t>(v) * W + u];
    return g.hit && g.z > 0 ? fb / g.z : 0.0;
  };
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const PixelGeometry& g = geo[static_cast<std::size_t>(v) * W + u];
      if (!g.hit) continue;
      const double u_graze = rng.uniform(), u_edge = rng.uniform(), u_drop = rng.uniform();
      const double noise = rng.normal();
      if (!g.measurable) continue;
      double d = fb / g.z;
      if (p.noise) {
        if (u_graze < g.grazing) continue;
        // The correlation window straddles a depth step: the disparity there is ambiguous and the Kinect
        // usually reports nothing (the dark rims around objects in Kinect v1 depth images).
        bool edge = false;
        const int du[4] = {-1, 1, 0, 0}, dv[4] = {0, 0, -1, 1};
        for (int k = 0; k < 4 && !edge; ++k) {
          const int uu = u + du[k], vv = v + dv[k];
          if (uu < 0 || vv < 0 || uu >= W || vv >= H) continue;
          edge = std::abs(disparity(uu, vv) - d) > p.edge_disparity_px;
        }
        if (edge && u_edge < p.edge_dropout) continue;
        if (u_drop < p.random_dropout) continue;
        d += sigma_d * noise;
      } else if (g.grazing > 0.5) {
        continue;  // ideal sensor: a hard incidence limit halfway through the ramp
      }
      if (p.disparity_step_px > 0) d = std::round(d / p.disparity_step_px) * p.disparity_step_px;
      if (!(d > 0)) continue;
      const double z = fb / d;
      if (z < p.min_range_m || z > p.max_range_m) continue;
      const long raw = std::lround(z * cam.depth_scale);
      if (raw <= 0 || raw > 65535) continue;
      out.depth.at(u, v) = static_cast<std::uint16_t>(raw);
      out.labels.at(u, v) = g.label;
    }
  }
  return out;
}

}  // namespace demoseg::sim
