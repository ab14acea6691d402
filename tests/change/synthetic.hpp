#pragma once
// Synthetic Kinect frames of a wall with analytically known excavations, for the change-detection tests and
// the benchmark. The wall is a slab of material z in [wall_z, wall_z + thickness] in the world frame (camera 0
// looks along +z at it); excavations are convex solids removed from it (boxes, spheres), and cylinders stand
// in front as obstacles. Each pixel's ray is traced exactly, then Kinect v1 axial noise sigma(z) = 1.425e-3 z^2
// and the dataset's 1/5000 m depth quantization are applied.
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"
#include "demoseg/io/backproject.hpp"

namespace demoseg::test {

struct Box {
  Eigen::Vector3d lo, hi;
  double volume() const { return (hi - lo).prod(); }
};
struct Ball {
  Eigen::Vector3d c;
  double r;
};
struct Pillar {  // vertical (y) cylinder obstacle
  double x, z, r;
};
struct Rail {  // horizontal (x) cylinder obstacle: a conduit run along a course
  double y, z, r;
};

class SyntheticWall {
 public:
  CameraIntrinsics camera{640, 480, 580.0, 580.0, 319.5, 239.5, 5000.0};
  double wall_z = 1.0;        ///< m, front face of the wall in the world frame
  double thickness = 0.30;    ///< m; rays leaving the back see nothing (no reading)
  double noise_coeff = 1.425e-3;
  std::vector<Box> boxes;     ///< removed material
  std::vector<Ball> balls;    ///< removed material
  std::vector<Pillar> pillars;
  std::vector<Rail> rails;

  /// True wall plane in the world frame, normal toward the camera.
  Plane plane() const { return Plane(Eigen::Vector3d(0, 0, -1), wall_z); }

  /// Depth image seen from camera pose T_world_cam; seed < 0 disables noise.
  DepthImage render(const Pose& T_world_cam, int seed) const {
    DepthImage d(camera.width, camera.height);
    std::mt19937 rng(static_cast<unsigned>(std::max(seed, 0)));
    std::normal_distribution<double> gauss(0.0, 1.0);
    const Eigen::Matrix3d R = T_world_cam.linear();
    const Eigen::Vector3d o = T_world_cam.translation();
    for (int v = 0; v < camera.height; ++v)
      for (int u = 0; u < camera.width; ++u) {
        const Eigen::Vector3d r((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0);
        const auto s = trace(o, R * r);  // s = depth along the camera's z since r.z = 1
        if (!s) continue;
        double z = *s;
        if (seed >= 0) z += noise_coeff * z * z * gauss(rng);
        const long raw = std::lround(z * camera.depth_scale);
        if (raw > 0 && raw < 65536) d.at(u, v) = static_cast<std::uint16_t>(raw);
      }
    return d;
  }

  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(const Pose& T_world_cam, int seed) const {
    return io::backproject<pcl::PointXYZ>(render(T_world_cam, seed), camera);
  }

  /// Parameter s along o + s*dir of the first surface, if any.
  std::optional<double> trace(const Eigen::Vector3d& o, const Eigen::Vector3d& dir) const {
    double best = std::numeric_limits<double>::infinity();
    // An infinite cylinder along one axis: (o_a + s d_a - c_a)^2 + (o_z + s d_z - c_z)^2 = r^2, near root.
    auto cylinder = [&](double oa, double da, double ca, double cz, double r) {
      const double a = da * da + dir.z() * dir.z();
      const double b = 2 * ((oa - ca) * da + (o.z() - cz) * dir.z());
      const double c = (oa - ca) * (oa - ca) + (o.z() - cz) * (o.z() - cz) - r * r;
      const double disc = b * b - 4 * a * c;
      if (disc < 0) return;
      const double s = (-b - std::sqrt(disc)) / (2 * a);
      if (s > 0) best = std::min(best, s);
    };
    for (const auto& p : pillars) cylinder(o.x(), dir.x(), p.x, p.z, p.r);
    for (const auto& p : rails) cylinder(o.y(), dir.y(), p.y, p.z, p.r);
    if (dir.z() > 0) {
      double s = (wall_z - o.z()) / dir.z();
      // Walk out of the removed solids the ray is in; convex solids, so each exit is one solve.
      for (int guard = 0; guard < 64; ++guard) {
        const Eigen::Vector3d p = o + s * dir;
        if (p.z() > wall_z + thickness + 1e-12) {
          s = std::numeric_limits<double>::infinity();
          break;
        }
        double exit = s;
        for (const auto& b : boxes) {
          if (!(p.array() >= b.lo.array() - 1e-12).all() || !(p.array() <= b.hi.array() + 1e-12).all()) continue;
          double te = std::numeric_limits<double>::infinity();
          for (int k = 0; k < 3; ++k) {
            if (dir[k] > 0) te = std::min(te, (b.hi[k] - o[k]) / dir[k]);
            if (dir[k] < 0) te = std::min(te, (b.lo[k] - o[k]) / dir[k]);
          }
          exit = std::max(exit, te);
        }
        for (const auto& b : balls) {
          const Eigen::Vector3d w = o - b.c;
          if ((p - b.c).squaredNorm() > b.r * b.r + 1e-15) continue;
          const double a = dir.squaredNorm(), bb = 2 * w.dot(dir), c = w.squaredNorm() - b.r * b.r;
          exit = std::max(exit, (-bb + std::sqrt(std::max(0.0, bb * bb - 4 * a * c))) / (2 * a));
        }
        if (exit <= s) break;
        s = exit + 1e-9;
      }
      best = std::min(best, s);
    }
    if (!std::isfinite(best)) return std::nullopt;
    return best;
  }
};

/// Volume of a spherical cap of height h cut from a ball of radius r.
inline double capVolume(double r, double h) { return M_PI * h * h * (3 * r - h) / 3.0; }

/// A pose from a translation and a rotation about the camera's y axis (yaw, rad).
inline Pose cameraPose(const Eigen::Vector3d& t, double yaw = 0.0) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = t;
  return T;
}

}  // namespace demoseg::test
