#pragma once
// Shared helpers: the bundled dataset, and a tiny analytic ray caster for unit scenes (planes and one
// cylinder) with the Kinect noise model, so unit tests know their ground truth exactly.
#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "demoseg/core/noise.hpp"
#include "demoseg/core/types.hpp"
#include "demoseg/io/dataset.hpp"

namespace demoseg::test {

inline std::string mockup30() { return std::string(DEMOSEG_SOURCE_DIR) + "/data/mockup30"; }

inline CameraIntrinsics kinect() { return CameraIntrinsics{640, 480, 580.0, 580.0, 319.5, 239.5, 5000.0}; }

/// A scene of planes (each optionally limited to a rectangle in x/y) and capped cylinders, in camera
/// coordinates; render() returns an organized cloud with axial noise sigma(z) (no quantization).
struct UnitScene {
  struct Rect {
    Plane plane;
    double xmin = -1e9, xmax = 1e9, ymin = -1e9, ymax = 1e9;  ///< bounds on the hit point
  };
  std::vector<Rect> planes;
  std::vector<Cylinder> cylinders;
  double noise_scale = 1.0;

  pcl::PointCloud<pcl::PointXYZ> render(const CameraIntrinsics& c, std::uint64_t seed) const {
    pcl::PointCloud<pcl::PointXYZ> cloud(c.width, c.height);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0.0, 1.0);
    DepthNoiseModel noise;
    for (int v = 0; v < c.height; ++v)
      for (int u = 0; u < c.width; ++u) {
        const Eigen::Vector3d ray((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0);
        double best = 1e9;
        for (const auto& r : planes) {
          const double den = r.plane.normal().dot(ray);
          if (std::abs(den) < 1e-9) continue;
          const double t = -r.plane.d() / den;
          const Eigen::Vector3d p = t * ray;
          if (t > 0 && t < best && p.x() >= r.xmin && p.x() <= r.xmax && p.y() >= r.ymin && p.y() <= r.ymax) best = t;
        }
        for (const auto& cy : cylinders) {
          // |(t ray - p) x d| = r
          const Eigen::Vector3d a = ray.cross(cy.direction), b = (-cy.point).cross(cy.direction);
          const double A = a.squaredNorm(), B = 2 * a.dot(b), C = b.squaredNorm() - cy.radius * cy.radius;
          const double disc = B * B - 4 * A * C;
          if (A < 1e-12 || disc < 0) continue;
          const double t = (-B - std::sqrt(disc)) / (2 * A);
          const Eigen::Vector3d p = t * ray;
          if (t > 0 && t < best && std::abs(cy.direction.dot(p - cy.point)) <= 0.5 * cy.length) best = t;
        }
        auto& out = cloud.at(u, v);
        if (best > 1e8) {
          out.x = out.y = out.z = NAN;
          continue;
        }
        const Eigen::Vector3d p = best * ray;
        const double z = p.z() + noise_scale * noise.axialSigma(p.z()) * g(rng);
        out = pcl::PointXYZ(static_cast<float>(ray.x() * z), static_cast<float>(ray.y() * z), static_cast<float>(z));
      }
    return cloud;
  }
};

}  // namespace demoseg::test
