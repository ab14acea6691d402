// Hull volumes against exact geometry: lattices of points filling solids whose volumes are known in closed form.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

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

TEST_CASE("slivers between lattice sheets, flat in doubles, get an exact alpha: no assertion, no NaN, the box's volume", "[change][hull]") {
  // Two sheets of voxel centres in float (what the volumetric diff feeds the alpha shape), rotated and
  // placed a metre or two from the camera. After centring, some Delaunay slivers between the sheets have a
  // determinant that rounds to exactly 0 in doubles: Epick's squared_radius asserted on those (8 of these
  // 1000 sets, trials 34, 146, 320, ...), which a debug or sanitizer build turned into an exception in the closed loop.
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int checked = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::Matrix3f R =
        Eigen::AngleAxisf(3.14f * u(rng), Eigen::Vector3f(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    const Eigen::Vector3f at(2.0f * u(rng), 2.0f * u(rng), 1.5f + u(rng));
    const float s = 0.01f;
    const int n = 4 + static_cast<int>(rng() % 12), m = 4 + static_cast<int>(rng() % 12);
    const int gap = 1 + static_cast<int>(rng() % 3);
    std::vector<Eigen::Vector3d> pts;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j)
        for (int k = 0; k < 2; ++k) {
          const Eigen::Vector3f p(i * s, j * s, k * gap * s);
          pts.push_back((R * p + at).cast<double>());
        }
    const double box = (n - 1) * s * (m - 1) * s * gap * s;
    INFO("trial " << trial << ": " << n << " x " << m << " x 2 sheets, " << gap << " steps apart");
    AlphaShapeResult a, big;
    REQUIRE_NOTHROW(a = alphaShapeVolume(pts, std::nullopt));
    REQUIRE_NOTHROW(big = alphaShapeVolume(pts, 1.0));
    // float coordinates 2 m out carry ~1e-7 m of rounding on 1 cm features: 1e-3 of the volume is generous.
    REQUIRE(big.volume_m3 == Approx(box).epsilon(1e-3));
    REQUIRE(std::isfinite(a.optimal_alpha_m2));
    REQUIRE(a.volume_m3 <= big.volume_m3 * (1 + 1e-9));
    ++checked;
  }
  CHECK(checked == 1000);
}
