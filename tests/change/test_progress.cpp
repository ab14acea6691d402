// Task progress (ProgressTracker) against exact ground truth: synthetic frames of a wall whose removed bricks
// are known, each step diffed from its own camera pose, as the closed loop does from one base pose per
// sub-task. What is checked is the accumulation on frame 0's plane: that steps which only share edges add
// up, and that a place demolished twice counts once.
#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>
#include <vector>

#include "demoseg/change/diff.hpp"
#include "demoseg/change/progress.hpp"
#include "synthetic.hpp"

using namespace demoseg;
using namespace demoseg::change;
using test::Box;
using test::SyntheticWall;

namespace {

constexpr double kBrickW = 0.07, kBrickH = 0.045;  // the paper's mock-up bricks (Fig. 8)

Box pocket(double x, double y, double depth) {
  return {Eigen::Vector3d(x, y, 1.0), Eigen::Vector3d(x + kBrickW, y + kBrickH, 1.0 + depth)};
}

// One step: `before` seen from T_0_b, `after` from T_0_a, both poses known exactly in frame 0.
DiffResult diffStep(const SyntheticWall& before, const SyntheticWall& after, const Pose& T_0_b, const Pose& T_0_a,
                    int seed) {
  const Scan b = toScan<pcl::PointXYZ>(before.cloud(T_0_b, seed), Pose::Identity(), "before");
  const Scan a = toScan<pcl::PointXYZ>(after.cloud(T_0_a, seed + 1), T_0_b.inverse() * T_0_a, "after");
  return ChangeDetector().run(b, a, before.plane().transformed(T_0_b.inverse()));
}

// The camera of step k: a few centimetres and about a degree from frame 0's, different every step (the
// loop's base poses differ by its relocation error and its sub-tasks' spacing), so no two steps share a grid.
Pose stepPose(int k) {
  const double s = std::sin(1.7 * k + 0.3), c = std::cos(2.3 * k + 0.1);
  Pose T = test::cameraPose({0.04 * s, 0.015 * c, -0.02 * c}, (1.2 * s) * M_PI / 180.0);
  T.linear() = T.linear() * Eigen::AngleAxisd(0.8 * c * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return T;
}

}  // namespace

TEST_CASE("progress: bricks pushed one by one from different poses add up, where they share only edges",
          "[change][progress]") {
  // A course of six adjacent bricks, then the course above: 12 steps, each from its own pose. The bricks
  // share edges with the ones pushed before them, so every step's rim cells are cells an earlier step also
  // holds in part. Tolerances: each step's area is within 5 % of its brick (3 % for a brick in an intact
  // wall, test_diff's first case, plus the rim of the older holes beside it, whose dropouts the diff
  // weighs by DiffParams::edge_dropout, and the side walls of the holes beside it); the face part of each,
  // the brick's front, within 3 %; the progress within 2 % of the truth, the steps' errors being partly
  // random. (The union of the steps' cells on frame 0's grid read 5 % low here: the grids of two poses meet
  // off by a fraction of a cell along every shared edge.)
  SyntheticWall wall;
  ProgressTracker tracker(wall.plane());
  tracker.setInitial(toScan<pcl::PointXYZ>(wall.cloud(Pose::Identity(), 1), Pose::Identity(), "frame 0"));
  double sum = 0, cumulative = 0;
  int step = 0;
  for (int row = 0; row < 2; ++row)
    for (int col = 0; col < 6; ++col, ++step) {
      SyntheticWall after = wall;
      after.boxes.push_back(pocket(-0.21 + kBrickW * col, -0.045 + kBrickH * row, 0.035));
      const Pose T = stepPose(step);
      const DiffResult d = diffStep(wall, after, T, T, 10 + 2 * step);
      INFO("step " << step << ": " << d.area_m2 * 1e4 << " cm^2");
      REQUIRE(d.status == DiffResult::Status::Ok);
      CHECK(d.area_m2 == Approx(kBrickW * kBrickH).epsilon(0.05));
      // Its face part is the brick's front alone: the older holes' side walls it also measured (their
      // projected footprints, the 5 % above) lie behind the face.
      CHECK(d.face_area_m2 == Approx(kBrickW * kBrickH).epsilon(0.03));
      CHECK(d.face_area_m2 <= d.area_m2 * (1 + 1e-9));
      const StepProgress p = tracker.addStep(d, T);
      sum += d.area_m2;
      cumulative = p.cumulative_area_m2;
      wall = after;
    }
  INFO("progress " << cumulative * 1e4 << " cm^2, sum of the steps' areas " << sum * 1e4 << " cm^2");
  CHECK(cumulative == Approx(12 * kBrickW * kBrickH).epsilon(0.02));
  CHECK(cumulative <= sum * (1 + 1e-9));  // never more than the steps measured
}

TEST_CASE("progress: a place demolished twice counts once", "[change][progress]") {
  // An excavation deepened in a second step, seen from another pose: its face area is already demolished,
  // so the progress stays where the first step put it, though the second diff measures the same area
  // again. 5 %: a 2 cm pocket's rim (its side walls, seen obliquely) measures a little short of the face.
  SyntheticWall wall, shallow, deep;
  shallow.boxes = {pocket(-0.03, -0.02, 0.02)};
  deep.boxes = {pocket(-0.03, -0.02, 0.035)};
  ProgressTracker tracker(wall.plane());
  tracker.setInitial(toScan<pcl::PointXYZ>(wall.cloud(Pose::Identity(), 1), Pose::Identity(), "frame 0"));
  const DiffResult d1 = diffStep(wall, shallow, stepPose(1), stepPose(1), 3);
  const DiffResult d2 = diffStep(shallow, deep, stepPose(2), stepPose(2), 5);
  INFO("first " << d1.area_m2 * 1e4 << " cm^2 (face " << d1.face_area_m2 * 1e4 << "), second " << d2.area_m2 * 1e4
                 << " cm^2 (face " << d2.face_area_m2 * 1e4 << ")");
  REQUIRE(d1.area_m2 == Approx(kBrickW * kBrickH).epsilon(0.05));
  REQUIRE(d2.area_m2 > 0.5 * kBrickW * kBrickH);  // the second step does see its floor go deeper
  CHECK(d2.face_area_m2 < 0.02 * kBrickW * kBrickH);
  const double after1 = tracker.addStep(d1, stepPose(1)).cumulative_area_m2;
  const double after2 = tracker.addStep(d2, stepPose(2)).cumulative_area_m2;
  INFO("progress " << after1 * 1e4 << " then " << after2 * 1e4 << " cm^2");
  CHECK(after2 == Approx(kBrickW * kBrickH).epsilon(0.05));
  CHECK(after2 < after1 + 0.02 * kBrickW * kBrickH);
}
