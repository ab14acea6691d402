// The Kinect v1 model against the physics it claims (Khoshelham & Elberink 2012; issue 3, item 2 and 9):
// every expectation here is computed from the analytic scene and the published error model, never from a
// reference rendering.
#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>
#include <vector>

#include "demoseg/sim/kinect.hpp"
#include "sim_support.hpp"

using namespace demoseg;
using demoseg::test::flatWall;
using demoseg::test::pixelRay;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Camera at the origin, turned by `yaw_rad` about the vertical (y) axis.
Pose yawed(double yaw_rad) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return T;
}

// True z (camera frame) of pixel (u, v) on the world plane z = z_wall, for a camera at the origin.
double trueZ(const CameraIntrinsics& c, const Pose& T, double z_wall, int u, int v) {
  const Eigen::Vector3d dc = pixelRay(c, u, v);
  const Eigen::Vector3d dw = T.linear() * dc;
  return z_wall / dw.z() * dc.z();
}

struct Spread {
  double rms_residual_m = 0;  // measured
  double rms_expected_m = 0;  // from the model
  std::size_t n = 0;
};

// Depth residuals against the analytic plane over the central 400 x 300 pixels (no image-border effects).
Spread measure(const sim::KinectParams& p, const Pose& T, double z_wall, bool quantized, std::uint64_t seed) {
  const sim::Scene scene = flatWall(z_wall);
  sim::Rng rng(seed);
  const auto f = sim::renderKinect(scene, T, p, rng);
  const CameraIntrinsics& c = p.camera;
  const double png_step = 1.0 / c.depth_scale;
  double sr = 0, se = 0;
  std::size_t n = 0;
  for (int v = 90; v < 390; ++v)
    for (int u = 120; u < 520; ++u) {
      const std::uint16_t raw = f.depth.at(u, v);
      if (!raw) continue;
      const double z = trueZ(c, T, z_wall, u, v);
      const double r = raw / c.depth_scale - z;
      const double sigma = p.sigma_coeff_per_m * z * z;
      const double q = quantized ? p.quantizationStep(z) : 0.0;
      // Independent terms: Gaussian disparity noise, uniform disparity rounding (exact when the true
      // disparity's phase within a step is uniform, as on a tilted wall), uniform 0.2 mm PNG rounding.
      se += sigma * sigma + q * q / 12.0 + png_step * png_step / 12.0;
      sr += r * r;
      ++n;
    }
  return {std::sqrt(sr / n), std::sqrt(se / n), n};
}

double normalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

}  // namespace

TEST_CASE("axial noise on a flat wall at 1 m matches sigma(1 m) = 1.425 mm within 20 % (quantization off)",
          "[kinect][physics]") {
  sim::KinectParams p;
  p.disparity_step_px = 0;  // isolate the Gaussian disparity noise
  const Spread s = measure(p, Pose::Identity(), 1.0, false, 11);
  const double sigma_1m = 1.425e-3;
  INFO("measured " << s.rms_residual_m * 1e3 << " mm over " << s.n << " pixels, model " << sigma_1m * 1e3 << " mm");
  REQUIRE(s.n > 100000);
  // The 0.2 mm PNG step adds 0.058 mm in quadrature: 0.1 % of sigma, inside the tolerance.
  REQUIRE(s.rms_residual_m == Approx(sigma_1m).epsilon(0.20));
  REQUIRE(s.rms_residual_m == Approx(s.rms_expected_m).epsilon(0.05));
}

TEST_CASE("with 1/8 px disparity steps the spread on a wall about 1 m away is sqrt(sigma^2 + dz^2 / 12) "
          "within 20 %", "[kinect][physics]") {
  // At 1 m one disparity step is dz = z^2 / (f b) / 8 = 2.87 mm, larger than sigma = 1.43 mm: quantization
  // dominates. Turning the camera by 12 degrees spreads the true disparities over many steps, so their phase
  // within a step is uniform and the rounding error is exactly uniform with variance dz^2 / 12.
  sim::KinectParams p;
  const Spread s = measure(p, yawed(12.0 * kPi / 180.0), 1.0, true, 12);
  INFO("measured " << s.rms_residual_m * 1e3 << " mm, expected " << s.rms_expected_m * 1e3 << " mm over " << s.n);
  REQUIRE(p.quantizationStep(1.0) == Approx(1.0 / (580.0 * 0.075 * 8.0)).epsilon(1e-12));
  REQUIRE(s.rms_residual_m == Approx(s.rms_expected_m).epsilon(0.20));
  // sigma(1 m) alone would under-predict: the quantization must really be there.
  REQUIRE(s.rms_residual_m > 1.425e-3 * 1.2);
}

TEST_CASE("a wall squarely at 1 m has the exact spread of a rounded Gaussian disparity", "[kinect][physics]") {
  // All pixels share one true disparity d = f b / 1 m = 43.5 px, so the rounding error is not uniform; the
  // expected mean squared depth error is the sum over disparity levels k/8 of P(level) (f b / level - 1)^2.
  sim::KinectParams p;
  const double fb = p.camera.fx * p.baseline_m, sd = p.disparityNoisePx(), step = p.disparity_step_px;
  const double d = fb / 1.0;
  double expected = 0;
  for (int k = static_cast<int>((d - 8 * sd) / step); k <= static_cast<int>((d + 8 * sd) / step) + 1; ++k) {
    const double level = k * step;
    const double prob = normalCdf((level + step / 2 - d) / sd) - normalCdf((level - step / 2 - d) / sd);
    expected += prob * std::pow(fb / level - 1.0, 2);
  }
  expected += std::pow(1.0 / p.camera.depth_scale, 2) / 12.0;
  const Spread s = measure(p, Pose::Identity(), 1.0, true, 13);
  INFO("measured " << s.rms_residual_m * 1e3 << " mm, exact expectation " << std::sqrt(expected) * 1e3 << " mm");
  REQUIRE(s.rms_residual_m == Approx(std::sqrt(expected)).epsilon(0.05));
  REQUIRE(s.rms_residual_m == Approx(1.425e-3).epsilon(0.20));
}

TEST_CASE("every reading lies on the 1/8 px disparity lattice z = f b / (k / 8)", "[kinect][physics]") {
  sim::KinectParams p;
  const sim::Scene scene = flatWall(1.7);
  sim::Rng rng(3);
  const auto f = sim::renderKinect(scene, yawed(0.3), p, rng);
  const double fb = p.camera.fx * p.baseline_m;
  std::size_t n = 0, off = 0;
  for (std::uint16_t raw : f.depth.data) {
    if (!raw) continue;
    ++n;
    const double z = raw / p.camera.depth_scale;
    const double k = fb / z / p.disparity_step_px;
    // PNG rounding moves z by <= 0.1 mm (half of 1 / 5000 m), i.e. k by <= k * 0.1 mm / z.
    if (std::abs(k - std::round(k)) > 1.01 * k * 1.0e-4 / z) ++off;  // 1 % for the first-order bound
  }
  REQUIRE(n > 100000);
  REQUIRE(off == 0);
}

TEST_CASE("about 1 % of the readings on a plain wall drop out at random", "[kinect][physics]") {
  sim::KinectParams p;
  const sim::Scene scene = flatWall(1.2);
  sim::Rng rng(5);
  const auto f = sim::renderKinect(scene, Pose::Identity(), p, rng);
  const std::size_t missing = std::count(f.depth.data.begin(), f.depth.data.end(), std::uint16_t{0});
  const double frac = static_cast<double>(missing) / f.depth.data.size();
  INFO("missing fraction " << frac);
  // 307200 pixels: the binomial standard deviation of the fraction is 0.018 %.
  REQUIRE(frac == Approx(0.01).margin(0.001));
}

TEST_CASE("the projector's shadow is a band of f b (1/z1 - 1/z2) pixels on the left of an object",
          "[kinect][physics]") {
  // A 4 cm post with its front at z1 = 0.6 m before a wall at z2 = 1.2 m. The projector sits 7.5 cm to the
  // camera's right (+x), so the wall just left of the post is lit by nothing; right of it there is no shadow.
  sim::Scene scene = flatWall(1.2);
  sim::Box post;
  post.min = Eigen::Vector3d(-0.02, -2, 0.6);
  post.max = Eigen::Vector3d(0.02, 2, 0.65);
  post.label = kObstacle;
  post.id = 1;
  scene.addBox(post);
  scene.build();
  sim::KinectParams p;
  p.noise = false;  // geometry only: no random or edge dropouts to blur the count
  sim::Rng rng(1);
  const auto f = sim::renderKinect(scene, Pose::Identity(), p, rng);
  const double fb = p.camera.fx * p.baseline_m;
  const double expected_px = fb * (1.0 / 0.6 - 1.0 / 1.2);  // 36.25 px
  const int v = 240;
  const int post_left = static_cast<int>(std::ceil(p.camera.cx + p.camera.fx * (-0.02 / 0.6)));
  int shadow = 0;
  for (int u = post_left - 1; u >= 0 && f.depth.at(u, v) == 0; --u) ++shadow;
  INFO("shadow " << shadow << " px, expected " << expected_px);
  REQUIRE(f.labels.at(post_left + 1, v) == kObstacle);
  REQUIRE(std::abs(shadow - expected_px) <= 1.0);
  const int post_right = static_cast<int>(std::floor(p.camera.cx + p.camera.fx * (0.02 / 0.6)));
  for (int u = post_right + 1; u < post_right + 40; ++u) REQUIRE(f.depth.at(u, v) != 0);
}

TEST_CASE("readings go missing on depth edges with the configured probability", "[kinect][physics]") {
  sim::Scene scene = flatWall(1.2);
  sim::Box post;
  post.min = Eigen::Vector3d(-0.02, -2, 0.6);
  post.max = Eigen::Vector3d(0.02, 2, 0.65);
  post.id = 1;
  scene.addBox(post);
  scene.build();
  sim::KinectParams p;
  sim::Rng rng(8);
  const auto f = sim::renderKinect(scene, Pose::Identity(), p, rng);
  // The right edge (no shadow): the last post pixel and the first wall pixel straddle a 36 px disparity jump.
  const int post_right = static_cast<int>(std::floor(p.camera.cx + p.camera.fx * (0.02 / 0.6)));
  int missing = 0, n = 0;
  for (int v = 20; v < 460; ++v)
    for (int u : {post_right, post_right + 1}) {
      ++n;
      missing += f.depth.at(u, v) == 0;
    }
  const double frac = static_cast<double>(missing) / n;
  INFO("edge dropout " << frac << " over " << n << " pixels");
  // Edge dropout, plus the 1 % random one on the survivors: 0.7 + 0.3 * 0.01.
  REQUIRE(frac == Approx(p.edge_dropout + (1 - p.edge_dropout) * p.random_dropout).margin(0.05));
}

TEST_CASE("there are no readings beyond the grazing limit, and almost all well below it", "[kinect][physics]") {
  // Turn the camera 70 degrees away from the normal of a wall 25 cm ahead: incidence spans about 41..99
  // degrees across the image, and incidences up to about 86 degrees are still within the 4 m range.
  sim::KinectParams p;
  const Pose T = yawed(70.0 * kPi / 180.0);
  const double z_wall = 0.25;
  const sim::Scene scene = flatWall(z_wall);
  sim::Rng rng(4);
  const auto f = sim::renderKinect(scene, T, p, rng);
  std::size_t beyond = 0, beyond_valid = 0, below = 0, below_valid = 0;
  for (int v = 0; v < p.camera.height; ++v)
    for (int u = 0; u < p.camera.width; ++u) {
      const Eigen::Vector3d dw = T.linear() * pixelRay(p.camera, u, v);
      const double z = trueZ(p.camera, T, z_wall, u, v);
      if (!(dw.z() > 0) || z > p.max_range_m - 0.05 || z < p.min_range_m + 0.05) continue;
      // Camera-side incidence. A reading needs both the camera's and the projector's incidence below the limit,
      // so beyond it on the camera side there is never one; the projector's differs by the few degrees the
      // 7.5 cm baseline subtends, hence the 5 degree margin below the ramp.
      const double incidence = std::acos(dw.z()) * 180.0 / kPi;
      if (incidence > p.grazing_limit_deg) {
        ++beyond;
        beyond_valid += f.depth.at(u, v) != 0;
      } else if (incidence < p.grazing_start_deg - 5) {
        ++below;
        below_valid += f.depth.at(u, v) != 0;
      }
    }
  REQUIRE(beyond > 1000);
  REQUIRE(below > 1000);
  REQUIRE(beyond_valid == 0);
  REQUIRE(static_cast<double>(below_valid) / below > 0.97);
}

TEST_CASE("nothing nearer than 0.5 m or farther than 4 m is measured", "[kinect][physics]") {
  sim::KinectParams p;
  for (double z : {0.45, 4.2}) {
    sim::Rng rng(2);
    const auto f = sim::renderKinect(flatWall(z), Pose::Identity(), p, rng);
    REQUIRE(std::count(f.depth.data.begin(), f.depth.data.end(), std::uint16_t{0}) ==
            static_cast<long>(f.depth.data.size()));
    // The colour camera still sees the wall.
    REQUIRE(f.rgb.at(320, 240, 0) > 0);
  }
}

TEST_CASE("bad sensor parameters are rejected with the field's name", "[kinect]") {
  sim::KinectParams p;
  p.baseline_m = 0;
  REQUIRE_THROWS_WITH(p.validate(), Catch::Contains("baseline_m"));
  p = {};
  p.random_dropout = 1.5;
  REQUIRE_THROWS_WITH(p.validate(), Catch::Contains("dropout"));
}
