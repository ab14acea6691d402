#include <catch2/catch.hpp>

#include "demoseg/registration/preprocess.hpp"
#include "demoseg/segmentation/classify.hpp"
#include "demoseg/segmentation/feedback.hpp"
#include "demoseg/segmentation/obstacles.hpp"
#include "seg_support.hpp"

using namespace demoseg;

namespace {
// A wall 1 m in front of the camera with one vertical and one horizontal tube lying on it.
test::UnitScene wallWithTubes() {
  test::UnitScene s;
  s.planes.push_back({Plane(Eigen::Vector3d(0, 0, -1), 1.0)});
  Cylinder v;
  v.radius = 0.015;
  v.point = Eigen::Vector3d(-0.12, 0.0, 1.0 - v.radius);
  v.direction = Eigen::Vector3d::UnitY();
  v.length = 0.4;
  Cylinder h;
  h.radius = 0.01;
  h.point = Eigen::Vector3d(0.1, 0.1, 1.0 - h.radius);
  h.direction = Eigen::Vector3d::UnitX();
  h.length = 0.3;
  s.cylinders = {v, h};
  return s;
}
// A fitted cylinder on the true tube: its axis within axis_m of the true one, within 3 deg, the radius
// within radius_m.
bool onTube(const Obstacle& o, const Cylinder& truth, double axis_m, double radius_m) {
  if (o.type != Obstacle::Type::Cylinder) return false;
  const Eigen::Vector3d q = o.cylinder.point - truth.point;
  const double axis = (q - truth.direction * truth.direction.dot(q)).norm();
  const double ang = std::acos(std::min(1.0, std::abs(o.cylinder.direction.dot(truth.direction)))) * 180 / M_PI;
  return axis < axis_m && ang < 3 && std::abs(o.cylinder.radius - truth.radius) < radius_m;
}
}  // namespace

TEST_CASE("least squares recovers a noisy tube's radius within 1 mm and its axis within 2 mm", "[primitives]") {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0, 1);
  DepthNoiseModel noise;
  Cylinder truth;
  truth.point = Eigen::Vector3d(0.02, 0.0, 0.98);
  truth.direction = Eigen::Vector3d(0.1, 1, 0.05).normalized();
  truth.radius = 0.015;
  truth.length = 0.3;
  const Eigen::Vector3d u = truth.direction.unitOrthogonal(), w = truth.direction.cross(u);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 2000; ++i) {
    // The visible half only, as a camera at the origin sees it.
    const double a = std::uniform_real_distribution<double>(0, 2 * M_PI)(rng);
    const double t = std::uniform_real_distribution<double>(-0.15, 0.15)(rng);
    Eigen::Vector3d p = truth.point + t * truth.direction + truth.radius * (std::cos(a) * u + std::sin(a) * w);
    if ((p - truth.point - t * truth.direction).dot(-p) < 0) continue;
    p.z() += noise.sigma(p.z()) * g(rng);
    pts.push_back(p);
  }
  Cylinder init = truth;
  init.radius = 0.02;
  init.point += Eigen::Vector3d(0.004, 0, -0.004);
  init.direction = (truth.direction + Eigen::Vector3d(0.05, 0, 0)).normalized();
  double rms = 0;
  const Cylinder fit = refineCylinder(pts, init, &rms);
  REQUIRE(std::abs(fit.radius - truth.radius) < 0.001);
  const Eigen::Vector3d q = fit.point - truth.point;
  REQUIRE((q - truth.direction * truth.direction.dot(q)).norm() < 0.002);
  REQUIRE(std::acos(std::abs(fit.direction.dot(truth.direction))) < 1.0 * M_PI / 180);
  REQUIRE(rms < 2.5 * noise.sigma(1.0));
}

TEST_CASE("obstacle matching finds the two tubes on a wall as cylinders with their radii", "[primitives]") {
  const auto scene = wallWithTubes();
  const auto cam = test::kinect();
  const auto cloud = scene.render(cam, 11);
  const ScanView view = prepareScan(cloud, cam);
  const LabelImage labels = classifyPoints(view, scene.planes[0].plane, nullptr);
  const auto obstacles = fitObstacles(view, labels);
  REQUIRE(obstacles.size() == 2);
  for (const auto& truth : scene.cylinders) {
    bool found = false;
    for (const auto& o : obstacles) {
      if (onTube(o, truth, 0.005, 0.002)) {
        found = true;
        // The visible extent along the axis: the scene's length, to a couple of pixel footprints.
        REQUIRE(o.cylinder.length == Approx(truth.length).margin(0.02));
      }
    }
    INFO("tube of radius " << truth.radius);
    REQUIRE(found);
  }
}

TEST_CASE("obstacle matching splits tubes that cross into one cylinder each", "[primitives]") {
  // Services cross: a horizontal run and two vertical drops over it touch in the image and make one
  // cluster, in which no tube holds the share a lone tube's cluster gives (the 1.0 x 0.6 m wall's seed 16:
  // none of its three tubes fitted, and the planner kept off 315 voxels of "unexplained" obstacle instead).
  test::UnitScene s;
  s.planes.push_back({Plane(Eigen::Vector3d(0, 0, -1), 1.2)});
  const auto tube = [](double r, Eigen::Vector3d c, Eigen::Vector3d d, double len) {
    Cylinder t;
    t.radius = r;
    t.point = c + Eigen::Vector3d(0, 0, -r);
    t.direction = d;
    t.length = len;
    return t;
  };
  s.cylinders = {tube(0.012, Eigen::Vector3d(0.0, 0.05, 1.2), Eigen::Vector3d::UnitX(), 0.45),
                 tube(0.015, Eigen::Vector3d(-0.02, -0.05, 1.2), Eigen::Vector3d::UnitY(), 0.4),
                 tube(0.011, Eigen::Vector3d(0.06, 0.0, 1.2), Eigen::Vector3d::UnitY(), 0.25)};
  const auto cam = test::kinect();
  const ScanView view = prepareScan(s.render(cam, 13), cam);
  const LabelImage labels = classifyPoints(view, s.planes[0].plane, nullptr);
  const auto obstacles = fitObstacles(view, labels);
  for (const auto& truth : s.cylinders) {
    bool found = false;
    // The radius to 3 mm: at 1.2 m a 1 cm tube is 6-7 pixels across, and the crossings take part of its flanks.
    for (const auto& o : obstacles) found = found || onTube(o, truth, 0.006, 0.003);
    INFO("tube of radius " << truth.radius << " along " << truth.direction.transpose() << "; " << obstacles.size()
                           << " obstacles fitted");
    CHECK(found);
  }
}

TEST_CASE("the contact lines of tubes lying on a wall give back the wall plane", "[feedback]") {
  const auto scene = wallWithTubes();
  const Plane wall = scene.planes[0].plane;
  const Plane tilted = Plane(Eigen::Vector3d(0.02, 0.01, -1), 1.01);  // a drifted propagated plane
  const auto fb = planeFromContactLines(scene.cylinders, tilted, 0.05);
  REQUIRE(fb);
  REQUIRE(planeAngle(*fb, wall) < 1e-9);
  REQUIRE(std::abs(fb->d() - wall.d()) < 1e-9);
  REQUIRE(fb->normal().dot(wall.normal()) > 0);  // still facing the camera
  // Two tubes along one line do not define a plane.
  Cylinder a = scene.cylinders[1], b = a;
  b.point.x() += 0.5;
  REQUIRE_FALSE(planeFromContactLines({a, b}, wall, 0.05));
}
