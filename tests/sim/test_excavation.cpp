// Excavation scenarios (issue 3, item 5): volumes against closed forms, the rendered surface against the
// analytic digs, and the loss of a dominant plane.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>

#include "demoseg/io/dataset.hpp"
#include "demoseg/sim/excavation.hpp"
#include "sim_support.hpp"

using namespace demoseg;
using nlohmann::json;

namespace {

constexpr double kPi = 3.14159265358979323846;

json readScene(const std::string& folder) {
  std::ifstream in(folder + "/scene.json");
  return json::parse(in);
}

}  // namespace

TEST_CASE("a dig's closed-form volume matches numerical integration of its profile", "[excavation]") {
  const sim::Dig crater{{0, 0}, {0, 0}, 0.08, 0.04, 1};
  REQUIRE(crater.volume() == Approx(kPi * 0.08 * 0.08 * 0.04 / 3).epsilon(1e-12));
  const sim::Dig trench{{-0.1, 0.02}, {0.2, 0.02}, 0.03, 0.03, 1};
  // Midpoint rule on a 0.25 mm grid, independent of the simulator's height-field code.
  double v = 0;
  const double h = 0.00025;
  for (double x = -0.14 + h / 2; x < 0.24; x += h)
    for (double y = -0.02 + h / 2; y < 0.06; y += h) v += trench.depthAt(x, y) * h * h;
  REQUIRE(v == Approx(trench.volume()).epsilon(1e-4));
}

TEST_CASE("volume-pair: an intact and an excavated frame with an exactly known removed volume", "[excavation]") {
  auto dir = test::simulateInto("volume-pair", 2, 1, "vp");
  const std::string folder = dir->str() + "/ds";
  const auto ds = io::Dataset::open(folder);
  REQUIRE(ds.size() == 2);
  REQUIRE(ds.truePose(0)->isApprox(*ds.truePose(1)));  // a static camera
  const json s = readScene(folder);
  const double exact = s["volume_pair"]["removed_volume_m3"], analytic = s["volume_pair"]["removed_volume_analytic_m3"];
  // Closed form of the three disjoint digs: pi r^2 d / 3 for each crater, d (pi r^2 / 3 + L 16 r / 15) for
  // the trench.
  const double closed = kPi * 0.08 * 0.08 * 0.04 / 3 + kPi * 0.05 * 0.05 * 0.025 / 3 +
                        0.03 * (kPi * 0.03 * 0.03 / 3 + 0.35 * 16 * 0.03 / 15);
  REQUIRE(analytic == Approx(closed).epsilon(1e-12));
  // The rendered bilinear surface holds the same volume to the grid's sampling error.
  REQUIRE(exact == Approx(closed).epsilon(1e-4));
  REQUIRE(s["steps"][1]["removed_volume_m3"].get<double>() == Approx(exact).epsilon(1e-12));
  REQUIRE(s["steps"][0]["removed_volume_m3"].get<double>() == 0.0);
  // The three digs lie inside the static camera's view: the in-view integral is the whole volume, to the
  // summation's rounding (it adds the same node weights, skipping only unchanged nodes).
  REQUIRE(s["steps"][1]["removed_volume_in_view_m3"].get<double>() == Approx(exact).epsilon(1e-12));
}

TEST_CASE("the excavated wall's pixels lie on the analytic dug surface within 4 sigma", "[excavation][physics]") {
  auto dir = test::simulateInto("volume-pair", 2, 3, "vp-surface");
  const auto ds = io::Dataset::open(dir->str() + "/ds");
  sim::ExcavationScenario truth(0, sim::ExcavationScenario::Mode::VolumePair);
  sim::Rng unused(0);
  truth.advance(1, sim::BasePose{}, unused);
  const auto& digs = truth.digs();
  const auto h = [&](double x, double y) {
    double d = 0;
    for (const auto& g : digs) d += g.depthAt(x, y);
    return d;
  };
  const sim::KinectParams kp;
  const Pose T = *ds.truePose(1);
  const DepthImage d = ds.depth(1);
  const auto labels = *ds.labels(1);
  const auto& c = ds.camera();
  std::size_t n = 0, in_digs = 0, outside = 0;
  for (int v = 0; v < d.height; ++v)
    for (int u = 0; u < d.width; ++u) {
      if (!d.at(u, v) || labels.at(u, v) != kWall) continue;
      const double z = d.at(u, v) / c.depth_scale;
      const Eigen::Vector3d ray((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0);
      const Eigen::Vector3d p = T * (ray * z), dw = T.linear() * ray;
      const double e = 1e-4;
      const Eigen::Vector2d g((h(p.x() + e, p.y()) - h(p.x() - e, p.y())) / (2 * e),
                              (h(p.x(), p.y() + e) - h(p.x(), p.y() - e)) / (2 * e));
      // Moving along the ray by dz changes z - h(x, y) by dz (dw_z - grad h . dw_xy).
      const double gain = std::abs(dw.z() - g.dot(dw.head<2>()));
      const double bound = gain * (4 * kp.sigma_coeff_per_m * z * z + 0.5 * kp.quantizationStep(z) + 0.5 / c.depth_scale) + 2e-5;
      ++n;
      in_digs += h(p.x(), p.y()) > 0.005;
      if (std::abs(p.z() - h(p.x(), p.y())) > bound) ++outside;
    }
  INFO(n << " wall pixels (" << in_digs << " in the digs), " << outside << " off the surface");
  REQUIRE(in_digs > 10000);
  REQUIRE(static_cast<double>(outside) / n < 1e-3);
}

TEST_CASE("excavation removes volume at every step, up to about 8 cm deep, until no dominant plane is left",
          "[excavation]") {
  auto dir = test::simulateInto("excavation", 8, 1, "ex");
  const std::string folder = dir->str() + "/ds";
  const json s = readScene(folder);
  double sum = 0, seen_sum = 0;
  for (std::size_t k = 1; k < s["steps"].size(); ++k) {
    const double v = s["steps"][k]["removed_volume_m3"];
    REQUIRE(v > 0);
    sum += v;
    REQUIRE(s["steps"][k]["cumulative_removed_volume_m3"].get<double>() == Approx(sum).epsilon(1e-9));
    REQUIRE(s["steps"][k]["max_depth_m"].get<double>() <= 0.085);
    // The part dug where both frames look: never more than the step, and most of it (the tool works in front
    // of the robot, within 0.4 m of its axis; the view is 0.92 m wide at the 0.85 m standoff).
    const double seen = s["steps"][k]["removed_volume_in_view_m3"];
    CHECK(seen <= v * (1 + 1e-12));
    CHECK(seen >= 0.8 * v);
    seen_sum += seen;
  }
  CHECK(seen_sum < sum);  // seed 1 digs past the image edge on its first steps (docs/change.md)
  REQUIRE(s["steps"].back()["max_depth_m"].get<double>() > 0.06);
  // Fraction of wall readings within 1 cm of the intact face: the plane a RANSAC would find.
  const auto ds = io::Dataset::open(folder);
  const auto planar = [&](std::size_t k) {
    const Pose T = *ds.truePose(k);
    const DepthImage d = ds.depth(k);
    const auto labels = *ds.labels(k);
    const auto& c = ds.camera();
    std::size_t n = 0, on = 0;
    for (int v = 0; v < d.height; ++v)
      for (int u = 0; u < d.width; ++u) {
        if (!d.at(u, v) || labels.at(u, v) != kWall) continue;
        const double z = d.at(u, v) / c.depth_scale;
        const Eigen::Vector3d p = T * (Eigen::Vector3d((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0) * z);
        ++n;
        on += std::abs(p.z()) < 0.01;
      }
    return static_cast<double>(on) / n;
  };
  const double first = planar(0), last = planar(ds.size() - 1);
  INFO("planar fraction: frame 0 " << first << ", last " << last);
  REQUIRE(first > 0.99);
  REQUIRE(last < 0.5);
}
