// The paper's mock-up (Sect. 6.1, Fig. 8) and its bundled dataset, checked against the geometry the scene
// is made of: the published wall, the true plane, the tubes, and what a hole must show.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "demoseg/io/dataset.hpp"
#include "demoseg/sim/mockup.hpp"
#include "sim_support.hpp"

using namespace demoseg;
using nlohmann::json;

namespace {

json readScene(const std::string& folder) {
  std::ifstream in(folder + "/scene.json");
  return json::parse(in);
}

// Bound on the depth error of one reading at depth z: 4 sigma of the Gaussian disparity noise, half a
// disparity step of rounding, half a PNG step (0.1 mm).
double depthBound(const sim::KinectParams& p, double z) {
  return 4.0 * p.sigma_coeff_per_m * z * z + 0.5 * p.quantizationStep(z) + 0.5 / p.camera.depth_scale;
}

struct Pixel {
  int u, v;
  double z;
  Eigen::Vector3d ray_c;  // camera-frame direction with ray_c.z() = 1
  Eigen::Vector3d world;
};

Pixel backproject(const io::Dataset& ds, const DepthImage& d, const Pose& T, int u, int v) {
  const auto& c = ds.camera();
  Pixel p{u, v, d.at(u, v) / c.depth_scale, Eigen::Vector3d((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0), {}};
  p.world = T * (p.ray_c * p.z);
  return p;
}

std::string dataset() {
  // The bundled dataset when present (what users get); otherwise a fresh one made by the same command.
  static std::unique_ptr<test::TempDir> tmp;
  if (test::haveBundledMockup()) return test::bundledMockup();
  if (!tmp) tmp = test::simulateInto("mockup", 30, 1, "mockup");
  return tmp->str() + "/ds";
}

}  // namespace

TEST_CASE("the mock-up is Fig. 8: 90 bricks of 7 x 4.5 x 3.5 cm, 10 per course in 9 courses, tubes on its face",
          "[mockup]") {
  sim::MockupScenario s(1);
  REQUIRE(s.bricks().size() == 90);
  std::map<int, int> per_course;
  for (const auto& b : s.bricks()) {
    const Eigen::Vector3d size = b.max - b.min;
    REQUIRE(size.x() == Approx(0.07));
    REQUIRE(size.y() == Approx(0.045));
    REQUIRE(size.z() == Approx(0.035));
    REQUIRE(b.min.z() == Approx(0.0));  // front faces on the plane z = 0
    ++per_course[b.course];
  }
  REQUIRE(per_course.size() == 9);
  for (const auto& [c, n] : per_course) REQUIRE(n == 10);
  REQUIRE(s.tubes().size() >= 3);
  int vertical = 0, horizontal = 0;
  for (const auto& t : s.tubes()) {
    const Cylinder& c = t.cylinder;
    REQUIRE(c.radius >= 0.01);
    REQUIRE(c.radius <= 0.025);
    // Attached onto the front surface: the axis is one radius in front of the plane z = 0.
    REQUIRE(s.truePlane().signedDistance(c.point) == Approx(c.radius));
    vertical += std::abs(c.direction.y()) > 0.99;
    horizontal += std::abs(c.direction.x()) > 0.99;
  }
  REQUIRE(vertical >= 1);
  REQUIRE(horizontal >= 1);
}

TEST_CASE("the Kinect stands 0.7-1.0 m from the wall, which fills much of the image, with floor and room in view",
          "[mockup]") {
  const auto ds = io::Dataset::open(dataset());
  const Plane plane = *ds.scene()->plane;
  const Pose T = *ds.truePose(0);
  const double dist = plane.signedDistance(T.translation());
  REQUIRE(dist > 0.7);
  REQUIRE(dist < 1.0);
  const auto labels = *ds.labels(0);
  const DepthImage d = ds.depth(0);
  std::size_t wall = 0, floor = 0, room = 0;
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) {
      if (!d.at(u, v)) continue;
      const Pixel p = backproject(ds, d, T, u, v);
      wall += labels.at(u, v) == kWall;
      floor += labels.at(u, v) == kOther && std::abs(p.world.y()) < 0.02;
      room += labels.at(u, v) == kOther && p.world.z() > 1.4;  // the back wall, 1.5 m behind the front face
    }
  const double n = static_cast<double>(d.data.size());
  INFO("wall " << wall / n << ", floor " << floor / n << ", room " << room / n);
  REQUIRE(wall / n > 0.30);
  REQUIRE(floor / n > 0.05);
  REQUIRE(room / n > 0.05);
}

TEST_CASE("ground-truth wall pixels, back-projected with the true pose, lie on the true plane within 4 sigma",
          "[mockup][physics]") {
  const auto ds = io::Dataset::open(dataset());
  const sim::KinectParams kp;  // the dataset's sensor (scene.json "sensor")
  const Plane plane = *ds.scene()->plane;
  const Pose T = *ds.truePose(0);
  const DepthImage d = ds.depth(0);
  const auto labels = *ds.labels(0);
  std::size_t n = 0, outside = 0;
  double worst = 0;
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) {
      if (!d.at(u, v) || labels.at(u, v) != kWall) continue;
      const Pixel p = backproject(ds, d, T, u, v);
      // The running bond leaves the ends of alternate courses proud of the next: their little top faces
      // are wall but not front face.
      if (std::abs(p.world.x()) > 0.32) continue;
      // A depth error dz moves the point along its ray by dz * ray_c, i.e. off the plane by |n . R ray_c| dz.
      const double gain = std::abs(plane.normal().dot(T.linear() * p.ray_c));
      const double dist = std::abs(plane.signedDistance(p.world));
      const double bound = gain * depthBound(kp, p.z);
      ++n;
      worst = std::max(worst, dist / bound);
      if (dist > bound) ++outside;
    }
  INFO(n << " wall pixels, " << outside << " beyond 4 sigma + half a step; worst at " << worst << " of the bound");
  REQUIRE(n > 80000);
  // A Gaussian leaves 6.3e-5 of its mass beyond 4 sigma.
  REQUIRE(static_cast<double>(outside) / n < 3e-4);
}

TEST_CASE("obstacle pixels lie on the tubes of scene.json within 4 sigma", "[mockup][physics]") {
  const auto ds = io::Dataset::open(dataset());
  const sim::KinectParams kp;
  const auto& tubes = ds.scene()->cylinders;
  REQUIRE(tubes.size() >= 3);
  const Pose T = *ds.truePose(0);
  const DepthImage d = ds.depth(0);
  const auto labels = *ds.labels(0);
  std::size_t n = 0, outside = 0;
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) {
      if (!d.at(u, v) || labels.at(u, v) != kObstacle) continue;
      const Pixel p = backproject(ds, d, T, u, v);
      double best = 1e9;
      for (const Cylinder& c : tubes) {
        const Eigen::Vector3d w = p.world - c.point;
        // Distance to the finite cylinder's surface (lateral or cap, whichever is nearer the point).
        const double radial = (w - w.dot(c.direction) * c.direction).norm();
        const double along = std::abs(w.dot(c.direction));
        const double lateral = std::abs(radial - c.radius) + std::max(0.0, along - c.length / 2);
        const double cap = std::abs(along - c.length / 2) + std::max(0.0, radial - c.radius);
        best = std::min(best, std::min(lateral, cap));
      }
      ++n;
      if (best > p.ray_c.norm() * depthBound(kp, p.z)) ++outside;
    }
  INFO(n << " obstacle pixels, " << outside << " off the tubes");
  REQUIRE(n > 5000);
  REQUIRE(static_cast<double>(outside) / n < 1e-3);
}

TEST_CASE("a removed brick's pixels now see the room behind", "[mockup][physics]") {
  const std::string folder = dataset();
  const auto ds = io::Dataset::open(folder);
  const json scene = readScene(folder);
  const auto& c = ds.camera();
  std::size_t holes = 0, seen = 0, beyond = 0, on_face = 0;
  for (std::size_t k = 1; k < ds.size(); ++k) {
    const Pose T = *ds.truePose(k);
    const Pose Tinv = T.inverse();
    const DepthImage d = ds.depth(k);
    const auto labels = *ds.labels(k);
    for (const json& b : scene["bricks"]) {
      if (b["removed_at_frame"].is_null() || b["removed_at_frame"].get<int>() > static_cast<int>(k)) continue;
      const Eigen::Vector3d lo(b["min"][0], b["min"][1], 0), hi(b["max"][0], b["max"][1], 0);
      ++holes;
      // Sample the hole's front opening 1 cm in from its edges and look along the camera ray through it.
      for (double x = lo.x() + 0.01; x <= hi.x() - 0.01; x += 0.004)
        for (double y = lo.y() + 0.01; y <= hi.y() - 0.01; y += 0.004) {
          const Eigen::Vector3d pc = Tinv * Eigen::Vector3d(x, y, 0.0);
          const int u = static_cast<int>(std::lround(c.fx * pc.x() / pc.z() + c.cx));
          const int v = static_cast<int>(std::lround(c.fy * pc.y() / pc.z() + c.cy));
          if (u < 0 || v < 0 || u >= c.width || v >= c.height || !d.at(u, v)) continue;
          if (labels.at(u, v) == kObstacle) continue;  // a nearby tube seen obliquely in front of the opening
          ++seen;
          const Pixel p = backproject(ds, d, T, u, v);
          // The brick is gone: nothing may be measured on its front face ...
          if (std::abs(p.world.z()) < 0.004 && p.world.x() > lo.x() && p.world.x() < hi.x() &&
              p.world.y() > lo.y() && p.world.y() < hi.y()) {
            ++on_face;
          }
          // ... and what is measured lies behind the wall (floor and room), or on a neighbour's side face.
          if (labels.at(u, v) == kOther && p.world.z() > 0.035) ++beyond;
        }
    }
  }
  INFO(holes << " brick-frames removed, " << seen << " samples, " << beyond << " behind the wall, " << on_face
             << " on the removed face");
  REQUIRE(holes > 100);
  REQUIRE(on_face == 0);
  REQUIRE(static_cast<double>(beyond) / seen > 0.8);
}

TEST_CASE("demolition pushes 1-4 reachable bricks per step, never one a tube is fixed in front of, and leaves "
          "none floating", "[mockup]") {
  const std::string folder = dataset();
  const json scene = readScene(folder);
  const auto& steps = scene["steps"];
  const auto& bricks = scene["bricks"];
  REQUIRE(steps.size() == 30);
  const double reach = sim::MockupParams{}.reach_m;
  for (std::size_t k = 1; k < steps.size(); ++k) {
    const auto& removed = steps[k]["removed_bricks"];
    INFO("frame " << k);
    REQUIRE(removed.size() >= 1);
    REQUIRE(removed.size() <= 4);
    REQUIRE(steps[k]["removed_volume_m3"].get<double>() == Approx(removed.size() * 0.07 * 0.045 * 0.035));
    // Pushed from the stance of frame k-1 (the arm works, then the base moves).
    const double base_x = steps[k - 1]["base_true"][0];
    for (int id : removed) {
      const auto& b = bricks[id];
      REQUIRE_FALSE(b["fixed_by_tube"].get<bool>());
      REQUIRE(b["removed_at_frame"].get<int>() == static_cast<int>(k));
      const double cx = 0.5 * (b["min"][0].get<double>() + b["max"][0].get<double>());
      REQUIRE(std::abs(cx - base_x) <= reach + 1e-9);
    }
  }
  // Support: at every frame, each present brick above course 0 rests on a present brick or is held by a tube.
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const auto present = [&](const json& b) {
      return b["removed_at_frame"].is_null() || b["removed_at_frame"].get<int>() > static_cast<int>(k);
    };
    for (const json& b : bricks) {
      if (!present(b) || b["course"].get<int>() == 0 || b["fixed_by_tube"].get<bool>()) continue;
      bool held = false;
      for (const json& s : bricks) {
        if (s["course"].get<int>() != b["course"].get<int>() - 1 || !present(s)) continue;
        held = held || std::min(b["max"][0].get<double>(), s["max"][0].get<double>()) -
                               std::max(b["min"][0].get<double>(), s["min"][0].get<double>()) > 1e-3;
      }
      INFO("frame " << k << " brick " << b["id"]);
      REQUIRE(held);
    }
  }
  // The tubes stay: they are listed once, as static obstacles, and are still seen at the last frame.
  const auto ds = io::Dataset::open(folder);
  const auto last = *ds.labels(ds.size() - 1);
  REQUIRE(std::count(last.data.begin(), last.data.end(), std::uint8_t{kObstacle}) > 5000);
}

TEST_CASE("the bundled odometry drifts from the true poses by at most 3.5 % of the distance driven", "[mockup]") {
  const auto ds = io::Dataset::open(dataset());
  REQUIRE((ds.odometry(0).translation() - ds.truePose(0)->translation()).norm() < 1e-6);
  double driven = 0;
  for (std::size_t k = 1; k < ds.size(); ++k) {
    driven += (ds.truePose(k)->translation() - ds.truePose(k - 1)->translation()).norm();
    const double err = (ds.odometry(k).translation() - ds.truePose(k)->translation()).norm();
    INFO("frame " << k << ": " << err * 1e3 << " mm after " << driven << " m");
    REQUIRE(err <= 0.035 * driven + 0.002);
  }
  REQUIRE(driven > 0.5);
}
