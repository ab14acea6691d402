#pragma once
// The simulated world as analytic primitives, and exact ray casting against them: axis-aligned boxes
// (bricks, floor, room walls), finite capped cylinders (tubes) and one height-field wall (excavation).
// World frame (docs/simulator.md): x right along the wall, y down (gravity), z from the robot toward the wall.
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"

namespace demoseg::sim {

using Colour = std::array<std::uint8_t, 3>;  ///< sRGB albedo, 0..255

struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir = Eigen::Vector3d::UnitZ();  ///< unit length
};

/// What a ray hit. `t` is the distance along the (unit) ray in metres.
struct Hit {
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< unit, facing the ray's origin side
  Label label = kNoReading;
  Colour albedo{0, 0, 0};
  int object = -1;  ///< id of the primitive (brick id, tube index, ...), -1 for none
  bool valid() const { return object >= 0 || label != kNoReading; }
};

struct Box {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  Label label = kOther;
  Colour albedo{128, 128, 128};
  int id = -1;
};

struct Tube {
  Cylinder cylinder;  ///< world frame; the dataset's obstacle ground truth
  Colour albedo{200, 200, 200};
  int id = -1;
};

/// A straight tube fixed on the wall's front face z = 0 (its axis one radius in front of it), vertical or
/// horizontal, as the scenarios lay out their services.
struct WallTubeSpec {
  bool vertical;
  double along_min_m, along_max_m;  ///< y range (vertical) or x range (horizontal), world
  double across_m;                  ///< x (vertical) or y (horizontal), world
  double radius_m;
  Colour albedo;
};
Tube tubeOnWall(const WallTubeSpec& spec, int id);

/// A wall whose front face is z = z_front + h(x, y), h >= 0 being how deep the wall has been dug at (x, y).
/// h is sampled on a regular grid and bilinearly interpolated between nodes; outside the grid h = 0. The
/// rendered surface *is* this bilinear surface, so the volume below it is known exactly (excavatedVolume()).
/// The wall is solid from its front surface to z_back over [x_min, x_max] x [y_min, y_max].
struct HeightFieldWall {
  double x_min = -2, x_max = 2, y_min = -2.5, y_max = 0;  ///< wall extent, metres
  double z_front = 0.0, z_back = 0.25;                     ///< intact front face and back face, metres
  double grid_x0 = 0, grid_y0 = 0;                         ///< world x, y of node (0, 0), metres
  double cell_m = 0.002;                                   ///< node spacing, metres
  int nx = 0, ny = 0;                                      ///< node counts
  std::vector<double> depth_m;                             ///< h at node (i, j) = depth_m[j * nx + i], >= 0
  Label label = kWall;
  Colour albedo{170, 165, 155};
  int id = -1;

  double depthAt(double x, double y) const;           ///< bilinear h(x, y), 0 outside the grid
  Eigen::Vector2d gradientAt(double x, double y) const;  ///< (dh/dx, dh/dy) by central differences
  double maxDepth() const;
  /// Largest |grad h| of the bilinear surface (a Lipschitz bound: within a cell each partial derivative
  /// interpolates the node differences along it), for safe ray-march steps.
  double maxSlope() const;
  /// Exact integral of h over the plane: the volume removed from the intact wall, m^3 (trapezoid weights over
  /// the nodes integrate a bilinear interpolant exactly).
  double excavatedVolume() const;
};

/// A static snapshot of the world. Bricks and other small boxes are indexed by a uniform grid over the wall
/// plane (x, y), so a camera ray tests only the few bricks its footprint crosses.
class Scene {
 public:
  void addBox(const Box& b);
  void addTube(const Tube& t);
  void setHeightField(const HeightFieldWall& w) { height_field_ = w; has_height_field_ = true; }
  /// Builds the acceleration grid; call after the last add and before intersecting.
  void build();

  /// Nearest hit with t in (t_min, t_max); false if none.
  bool intersect(const Ray& ray, double t_min, double t_max, Hit* hit) const;
  /// True if anything lies on the ray with t in (t_min, t_max) (shadow rays).
  bool occluded(const Ray& ray, double t_min, double t_max) const;

  const std::vector<Box>& boxes() const { return boxes_; }
  const std::vector<Tube>& tubes() const { return tubes_; }
  const HeightFieldWall* heightField() const { return has_height_field_ ? &height_field_ : nullptr; }

 private:
  template <bool AnyHit>
  bool trace(const Ray& ray, double t_min, double t_max, Hit* hit) const;

  std::vector<Box> boxes_;
  std::vector<Tube> tubes_;
  HeightFieldWall height_field_;
  double height_field_max_m_ = 0.0, height_field_slope_ = 0.0;
  bool has_height_field_ = false;
  bool built_ = false;
  // Grid over small boxes (largest side below kGridBoxMaxSize_m); large boxes are always tested.
  std::vector<int> large_boxes_;
  Eigen::Vector3d grid_min_ = Eigen::Vector3d::Zero(), grid_max_ = Eigen::Vector3d::Zero();
  double cell_x_ = 1, cell_y_ = 1;
  int gnx_ = 0, gny_ = 0;
  std::vector<std::vector<int>> cells_;
};

/// Slab test; on a hit fills t and the outward normal of the entered face (ray origin outside the box).
bool intersectBox(const Box& b, const Ray& ray, double t_min, double t_max, double* t, Eigen::Vector3d* n);
/// Finite cylinder with flat end caps; fills t and the outward normal.
bool intersectCylinder(const Cylinder& c, const Ray& ray, double t_min, double t_max, double* t,
                       Eigen::Vector3d* n);
/// Height-field wall, by ray marching through the slab that can hold the surface (z_front .. z_front +
/// max_depth_m, max_depth_m >= maxDepth()) and bisection to 1e-7 m. Steps are as long as the slope bound
/// max_slope (>= maxSlope()) proves safe, at least 0.1 mm and at most 5 mm. Rays may start in front of the
/// wall or in the air of a crater (shadow rays). The wall's sides are not modelled: make it wider than any
/// view of it.
bool intersectHeightField(const HeightFieldWall& w, double max_depth_m, double max_slope, const Ray& ray,
                          double t_min, double t_max, double* t, Eigen::Vector3d* n);

}  // namespace demoseg::sim
