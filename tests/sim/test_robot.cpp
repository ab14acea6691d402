// The youBot's odometry against what wheel odometry does: error growing with the distance driven, a drift
// of 1-3 % of it, and a heading random walk (issue 3, item 3).
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "demoseg/sim/robot.hpp"

using namespace demoseg;

namespace {

struct Errors {
  std::vector<double> position_m, yaw_rad, distance_m;
};

// One run of `moves` sideways moves of 4 cm, back and forth within +-0.15 m as the scenarios drive.
Errors run(std::uint64_t seed, int moves) {
  sim::RobotParams p;
  sim::Robot robot(p, sim::BasePose{0, -0.95, 0}, sim::Rng::stream(seed, 2));
  Errors e;
  int dir = 1;
  for (int k = 0; k < moves; ++k) {
    if (std::abs(robot.odometry().x + dir * 0.04) > 0.15) dir = -dir;
    robot.drive(dir * 0.04);
    const auto& t = robot.truth();
    const auto& o = robot.odometry();
    e.position_m.push_back(std::hypot(o.x - t.x, o.z - t.z));
    e.yaw_rad.push_back(std::abs(o.yaw - t.yaw));
    e.distance_m.push_back(robot.distanceDriven());
  }
  return e;
}

}  // namespace

TEST_CASE("odometry error grows with the distance driven", "[robot][physics]") {
  // Averaged over 40 runs: the mean error after 0.4, 1.2 and 3.2 m of driving must increase.
  const int runs = 40;
  double e10 = 0, e30 = 0, e80 = 0;
  for (int s = 0; s < runs; ++s) {
    const Errors e = run(100 + s, 80);
    e10 += e.position_m[9] / runs;
    e30 += e.position_m[29] / runs;
    e80 += e.position_m[79] / runs;
  }
  INFO("mean position error " << e10 * 1e3 << " mm at 0.4 m, " << e30 * 1e3 << " mm at 1.2 m, " << e80 * 1e3
                              << " mm at 3.2 m");
  REQUIRE(e10 < e30);
  REQUIRE(e30 < e80);
}

TEST_CASE("odometry drifts by 1 to 3 % of the distance driven on a straight run", "[robot][physics]") {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    sim::Robot robot(sim::RobotParams{}, sim::BasePose{}, sim::Rng::stream(seed, 2));
    for (int k = 0; k < 25; ++k) robot.drive(0.04);  // 1 m in one direction
    const double err = std::hypot(robot.odometry().x - robot.truth().x, robot.odometry().z - robot.truth().z);
    const double frac = err / robot.distanceDriven();
    INFO("seed " << seed << ": " << frac * 100 << " % of " << robot.distanceDriven() << " m");
    // The per-run scale error is 1..3 %; per-move noise and heading error add at most a few tenths.
    REQUIRE(frac > 0.008);
    REQUIRE(frac < 0.035);
  }
}

TEST_CASE("the heading error is a random walk: its spread grows as the square root of distance",
          "[robot][physics]") {
  const int runs = 200;
  double v20 = 0, v80 = 0;
  for (int s = 0; s < runs; ++s) {
    const Errors e = run(1000 + s, 80);
    v20 += e.yaw_rad[19] * e.yaw_rad[19] / runs;
    v80 += e.yaw_rad[79] * e.yaw_rad[79] / runs;
  }
  const sim::RobotParams p;
  // Variance = walk^2 * distance: 0.8 m and 3.2 m.
  REQUIRE(v20 == Approx(p.odom_yaw_walk_rad_per_sqrt_m * p.odom_yaw_walk_rad_per_sqrt_m * 0.8).epsilon(0.3));
  REQUIRE(v80 == Approx(p.odom_yaw_walk_rad_per_sqrt_m * p.odom_yaw_walk_rad_per_sqrt_m * 3.2).epsilon(0.3));
}

TEST_CASE("the Kinect mount looks at its target on the wall", "[robot]") {
  const Pose T = sim::kinectMount(0.33, 0.10, 0.2025, 0.85);
  const Eigen::Vector3d axis = T.linear() * Eigen::Vector3d::UnitZ();
  // From (0, -0.33, 0.10) along the axis, 0.85 m ahead the ray is at height 0.2025 (y = -0.2025).
  const Eigen::Vector3d p = T.translation() + axis * (0.85 / axis.z());
  REQUIRE(p.y() == Approx(-0.2025).margin(1e-12));
  REQUIRE(axis.y() > 0);  // pitched down (y is down)
}
