// Ray casting against the analytic primitives, checked with closed-form intersections.
#include <catch2/catch.hpp>

#include <cmath>

#include "demoseg/core/error.hpp"
#include "demoseg/sim/excavation.hpp"
#include "demoseg/sim/geometry.hpp"

using namespace demoseg;

TEST_CASE("a ray meets a box at its entry face with the outward normal", "[geometry]") {
  sim::Box b;
  b.min = Eigen::Vector3d(-0.1, -0.1, 1.0);
  b.max = Eigen::Vector3d(0.1, 0.1, 1.2);
  double t;
  Eigen::Vector3d n;
  const sim::Ray r{Eigen::Vector3d(0.05, 0, 0), Eigen::Vector3d(0, 0, 1)};
  REQUIRE(sim::intersectBox(b, r, 0, 10, &t, &n));
  REQUIRE(t == Approx(1.0));
  REQUIRE(n.isApprox(Eigen::Vector3d(0, 0, -1)));
  const sim::Ray miss{Eigen::Vector3d(0.15, 0, 0), Eigen::Vector3d(0, 0, 1)};
  REQUIRE_FALSE(sim::intersectBox(b, miss, 0, 10, &t, &n));
}

TEST_CASE("a ray meets a finite cylinder where the quadratic says, and its caps", "[geometry]") {
  Cylinder c;
  c.point = Eigen::Vector3d(0, 0, 1);
  c.direction = Eigen::Vector3d(0, 1, 0);
  c.radius = 0.02;
  c.length = 0.4;
  double t;
  Eigen::Vector3d n;
  // Off-axis by 1 cm: the surface is at z = 1 - sqrt(r^2 - x^2).
  const sim::Ray r{Eigen::Vector3d(0.01, 0, 0), Eigen::Vector3d(0, 0, 1)};
  REQUIRE(sim::intersectCylinder(c, r, 0, 10, &t, &n));
  REQUIRE(t == Approx(1.0 - std::sqrt(0.02 * 0.02 - 0.01 * 0.01)).epsilon(1e-12));
  REQUIRE(n.isApprox(Eigen::Vector3d(0.01, 0, -std::sqrt(0.02 * 0.02 - 0.01 * 0.01)) / 0.02));
  // Beyond its length it is not there; along its axis one sees the cap.
  const sim::Ray past{Eigen::Vector3d(0, 0.25, 0), Eigen::Vector3d(0, 0, 1)};
  REQUIRE_FALSE(sim::intersectCylinder(c, past, 0, 10, &t, &n));
  const sim::Ray along{Eigen::Vector3d(0.005, -1, 1), Eigen::Vector3d(0, 1, 0)};
  REQUIRE(sim::intersectCylinder(c, along, 0, 10, &t, &n));
  REQUIRE(t == Approx(0.8));
  REQUIRE(n.isApprox(Eigen::Vector3d(0, -1, 0)));
}

TEST_CASE("a ray finds a crater's floor at the depth of the analytic profile", "[geometry]") {
  sim::ExcavationScenario s(1, sim::ExcavationScenario::Mode::VolumePair);
  sim::Rng rng(1);
  s.advance(1, sim::BasePose{}, rng);
  const sim::HeightFieldWall& w = s.wall();
  const auto& dig = s.digs().front();  // crater of radius 8 cm, 4 cm deep at (-0.12, -0.30)
  for (double dx : {0.0, 0.013, 0.031, 0.052, 0.077}) {
    const double x = dig.a.x() + dx, y = dig.a.y() + 0.004;
    const sim::Ray r{Eigen::Vector3d(x, y, -0.8), Eigen::Vector3d(0, 0, 1)};
    double t;
    Eigen::Vector3d n;
    REQUIRE(sim::intersectHeightField(w, w.maxDepth(), w.maxSlope(), r, 0, 10, &t, &n));
    // Bilinear sampling of a smooth profile on a 2 mm grid errs by at most max|h''| cell^2 / 8, and
    // max|h''| = 8 d / R^2 (at the rim) for d (1 - r^2/R^2)^2: 25 micrometres here.
    const double bound = 8 * dig.depth_m / (dig.radius_m * dig.radius_m) * w.cell_m * w.cell_m / 8 + 1e-7;
    REQUIRE(t - 0.8 == Approx(dig.depthAt(x, y)).margin(bound));
  }
  // An oblique ray agrees with the marched root of z = h(x, y) too.
  const Eigen::Vector3d o(-0.3, -0.1, -0.8), d = (Eigen::Vector3d(-0.1, -0.3, 0.03) - o).normalized();
  double t;
  Eigen::Vector3d n;
  REQUIRE(sim::intersectHeightField(w, w.maxDepth(), w.maxSlope(), sim::Ray{o, d}, 0, 10, &t, &n));
  const Eigen::Vector3d p = o + t * d;
  REQUIRE(p.z() == Approx(dig.depthAt(p.x(), p.y())).margin(2.6e-5));
}

TEST_CASE("the excavated volume integrates the bilinear height field exactly", "[geometry]") {
  sim::HeightFieldWall w;
  w.cell_m = 0.01;
  w.nx = 5;
  w.ny = 4;
  w.depth_m.assign(20, 0.0);
  // A pyramid of one node: its bilinear interpolant is four cell-sized tents of volume h * cell^2 / 4 each.
  w.depth_m[1 * 5 + 2] = 0.03;
  REQUIRE(w.excavatedVolume() == Approx(0.03 * 0.01 * 0.01).epsilon(1e-12));
}

TEST_CASE("a scene must be built before it is traced", "[geometry]") {
  sim::Scene s;
  sim::Box b;
  b.min = Eigen::Vector3d(0, 0, 0);
  b.max = Eigen::Vector3d(1, 1, 1);
  s.addBox(b);
  sim::Hit h;
  REQUIRE_THROWS_AS(s.intersect(sim::Ray{}, 0, 1, &h), ParameterError);
  b.max = b.min;
  REQUIRE_THROWS_AS(s.addBox(b), ParameterError);
}
