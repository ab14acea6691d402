// Hull volumes against exact geometry: lattices of points filling solids whose volumes are known in closed form.
#include <catch2/catch.hpp>

#include "demoseg/change/hull_volume.hpp"
#include "demoseg/core/error.hpp"

using namespace demoseg;
using namespace demoseg::change;

namespace {
// Lattice points (spacing s) of the union of axis-aligned boxes given as [x0,x1) x [y0,y1) x [z0,z1) in
// lattice steps, including the far faces.
std::vector<Eigen::Vector3d> lattice(const std::vector<std::array<int, 6>>& boxes, double s, const Eigen::Vector3d& at) {
  std::vector<Eigen::Vector3d> pts;
  int lo[3] = {1 << 20, 1 << 20, 1 << 20}, hi[3] = {-(1 << 20), -(1 << 20), -(1 << 20)};
  for (const auto& b : boxes)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], b[2 * k]), hi[k] = std::max(hi[k], b[2 * k + 1]);
  for (int i = lo[0]; i <= hi[0]; ++i)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int k = lo[2]; k <= hi[2]; ++k)
        for (const auto& b : boxes)
          if (i >= b[0] && i <= b[1] && j >= b[2] && j <= b[3] && k >= b[4] && k <= b[5]) {
            pts.push_back(at + s * Eigen::Vector3d(i, j, k));
            break;
          }
  return pts;
}
}  // namespace

TEST_CASE("the convex hull of a cube's lattice has the cube's volume to rounding", "[change][hull]") {
  const double s = 0.01;
  const auto pts = lattice({{0, 5, 0, 5, 0, 5}}, s, Eigen::Vector3d(0.3, -0.2, 1.1));
  const auto r = convexHullVolume(pts);
  CHECK_FALSE(r.degenerate);
  CHECK(r.volume_m3 == Approx(0.05 * 0.05 * 0.05).epsilon(1e-9));
  CHECK(r.hull_vertices >= 8);
}

TEST_CASE("the alpha shape of an L-shaped lattice is the L exactly, where the convex hull fills the notch", "[change][hull]") {
  const double s = 0.01;
  // An L of 6x3x2 + 3x3x2 cells (steps), i.e. 0.06x0.03x0.02 + 0.03x0.03x0.02 m^3.
  const auto pts = lattice({{0, 6, 0, 3, 0, 2}, {0, 3, 3, 6, 0, 2}}, s, Eigen::Vector3d(-0.1, 0.05, 0.9));
  const double l_volume = (6 * 3 + 3 * 3) * 2 * s * s * s;
  const double hull_volume = (6 * 6 - 0.5 * 3 * 3) * 2 * s * s * s;  // the notch's diagonal half is filled
  CHECK(convexHullVolume(pts).volume_m3 == Approx(hull_volume).epsilon(1e-9));
  // A lattice cube's circumradius is sqrt(3)/2 s: just above it every lattice cell is in. So is the
  // triangular prism at the notch's inner corner, (3,3)-(4,3)-(3,4) x [0,2], whose tetrahedra are cospherical
  // with a lattice cube (centre (3.5,3.5,.5), r^2 = 0.75 s^2); the rest of the notch has larger empty
  // spheres and stays out. The alpha solid is then exactly the L plus that prism (half a cell, 2 high).
  const double alpha = 1.01 * 0.75 * s * s;
  const auto r = alphaShapeVolume(pts, alpha);
  CHECK(r.alpha_m2 == alpha);
  CHECK(r.volume_m3 == Approx(l_volume + 0.5 * 2 * s * s * s).epsilon(1e-9));
  CHECK(r.interior_cells > 0);
  // Large alpha: the alpha solid is the convex hull.
  CHECK(alphaShapeVolume(pts, 1.0).volume_m3 == Approx(hull_volume).epsilon(1e-9));
  // Automatic: CGAL's optimal alpha for one component is reported and used.
  const auto a = alphaShapeVolume(pts, std::nullopt);
  CHECK(a.alpha_m2 == a.optimal_alpha_m2);
  CHECK(a.volume_m3 > 0.0);
  CHECK(a.volume_m3 <= hull_volume * (1 + 1e-9));
}

TEST_CASE("coplanar or tiny point sets have no volume and say so", "[change][hull]") {
  std::vector<Eigen::Vector3d> flat;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) flat.emplace_back(0.01 * i, 0.01 * j, 1.0);
  CHECK(convexHullVolume(flat).degenerate);
  CHECK(convexHullVolume(flat).volume_m3 == 0.0);
  CHECK(alphaShapeVolume(flat, std::nullopt).degenerate);
  CHECK(convexHullVolume({Eigen::Vector3d::Zero()}).degenerate);
}

TEST_CASE("an alpha of 0 or less is rejected", "[change][hull][errors]") {
  const std::vector<Eigen::Vector3d> pts{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  CHECK_THROWS_AS(alphaShapeVolume(pts, 0.0), ParameterError);
  CHECK_THROWS_WITH(alphaShapeVolume(pts, -1.0), Catch::Contains("alpha") && Catch::Contains("> 0"));
}
