// The tube check (DemolitionParams::tube_check, landmarks.hpp): the survey's tubes as landmarks for a pose
// registration gave. Ground truth: the simulator's camera pose and its tubes.
#include <catch2/catch.hpp>

#include <cmath>

#include "demoseg/autonomy/landmarks.hpp"
#include "demoseg/autonomy/sim_robot.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/sim/mockup.hpp"

using namespace demoseg;

namespace {
// The robot 0.75 m in front of the mock-up's face, square to it, and what it sees; the world frame (the
// wall's face z = 0, x along it) stands in for the model frame.
struct View {
  autonomy::SimRobotParams params;
  autonomy::Snapshot snap;
  Pose T_world_cam = Pose::Identity();
  std::vector<robot::Capsule> tubes;
};
View standingView(std::uint64_t seed) {
  View v;
  v.params.seed = seed;
  v.params.start_distance_min_m = v.params.start_distance_max_m = 0.75;
  v.params.start_yaw_max_deg = 0;
  v.params.start_lateral_max_m = 0;
  autonomy::SimRobot robot(v.params);
  v.snap = robot.snapshot();
  v.T_world_cam = robot.trueBase() * robot.model().params().T_base_camera;
  const sim::MockupScenario m(v.params.seed, v.params.wall);
  for (const sim::Tube& t : m.tubes()) v.tubes.push_back(robot::capsuleOf(t.cylinder));
  return v;
}
Pose slid(const Pose& T, double along_m) {
  Pose s = Pose::Identity();
  s.translation() = Eigen::Vector3d(along_m, 0, 0);
  return s * T;
}
}  // namespace

TEST_CASE("the tube check accepts the true pose and re-localises one slid along the wall", "[autonomy][landmarks]") {
  const View v = standingView(3);
  REQUIRE(!v.tubes.empty());
  const Eigen::Vector3d along(1, 0, 0);
  const autonomy::TubeCheckParams params;

  // The true pose: the pixels on the tubes' axes see the tubes (the sensor's noise at 0.8 m is a few mm,
  // the decision depth a tube's radius, at least 8 mm).
  const autonomy::TubeVerdict at_truth = autonomy::verifyOnTubes(v.snap.depth, v.snap.camera, v.T_world_cam, v.tubes, along);
  REQUIRE(at_truth.evidence);
  CHECK(at_truth.consistent);
  CHECK(at_truth.at_pose.contradictedFraction() < 0.05);

  // Slid by more than the tubes' diameter either way: contradicted, and the shift found is the slide, to the
  // pixel footprint at that range (0.8 m / 580 px = 1.4 mm) and the search step (2 mm) with margin.
  for (double slide : {0.05, -0.073, 0.12}) {
    CAPTURE(slide);
    const autonomy::TubeVerdict w = autonomy::verifyOnTubes(v.snap.depth, v.snap.camera, slid(v.T_world_cam, slide), v.tubes, along);
    REQUIRE(w.evidence);
    CHECK_FALSE(w.consistent);
    CHECK(w.at_pose.contradictedFraction() > params.max_contradicted);
    REQUIRE(w.relocalised);
    CHECK(std::abs(w.shift_m - slide) < 0.004);
    CHECK(w.at_shift.contradictedFraction() <= params.max_contradicted_shifted);
  }
}

TEST_CASE("the tube check refines a pose slid by less than a tube's radius, when asked", "[autonomy][landmarks]") {
  const View v = standingView(3);
  const Eigen::Vector3d along(1, 0, 0);
  autonomy::TubeCheckParams refine;
  refine.refine_m = 0.03;
  for (double slide : {0.008, -0.012}) {
    CAPTURE(slide);
    // Too little to contradict: every axis pixel still sees the tube's front. Not asked to refine: as given.
    const autonomy::TubeVerdict plain =
        autonomy::verifyOnTubes(v.snap.depth, v.snap.camera, slid(v.T_world_cam, slide), v.tubes, along, refine);
    CHECK(plain.consistent);
    CHECK_FALSE(plain.refined);
    CHECK(plain.shift_m == 0);
    // The score's peak (a pixel x off the axis sees the surface x^2 / 2r deeper) finds it, to 3 mm.
    const autonomy::TubeVerdict r =
        autonomy::verifyOnTubes(v.snap.depth, v.snap.camera, slid(v.T_world_cam, slide), v.tubes, along, refine, true);
    CHECK(r.consistent);
    REQUIRE(r.refined);
    CHECK(std::abs(r.shift_m - slide) < 0.003);
  }
  // At the true pose the refinement stays within the same 3 mm.
  const autonomy::TubeVerdict t = autonomy::verifyOnTubes(v.snap.depth, v.snap.camera, v.T_world_cam, v.tubes, along, refine, true);
  CHECK(std::abs(t.shift_m) < 0.003);
}

TEST_CASE("the tube check refuses a pose no shift explains and has no say without tubes in view", "[autonomy][landmarks]") {
  const View v = standingView(3);
  const Eigen::Vector3d along(1, 0, 0);
  // A slide beyond the search: contradicted, and nothing within +-1 cm puts the tubes where the image has them.
  autonomy::TubeCheckParams narrow;
  narrow.search_m = 0.01;
  narrow.refine_m = 0.0;
  const autonomy::TubeVerdict far = autonomy::verifyOnTubes(v.snap.depth, v.snap.camera, slid(v.T_world_cam, 0.06), v.tubes, along, narrow);
  CHECK_FALSE(far.consistent);
  CHECK_FALSE(far.relocalised);

  // Tubes outside the image: no evidence, the pose stands.
  std::vector<robot::Capsule> aside = v.tubes;
  for (auto& c : aside) {
    c.a.x() += 5.0;  // 5 m to the side: outside the 57 deg view from 0.8 m
    c.b.x() += 5.0;
  }
  const autonomy::TubeVerdict none = autonomy::verifyOnTubes(v.snap.depth, v.snap.camera, v.T_world_cam, aside, along);
  CHECK_FALSE(none.evidence);
  CHECK(none.consistent);
  CHECK_FALSE(none.relocalised);

  // Bad parameters and directions are named.
  autonomy::TubeCheckParams bad;
  bad.max_contradicted = 1.5;
  CHECK_THROWS_WITH(autonomy::verifyOnTubes(v.snap.depth, v.snap.camera, v.T_world_cam, v.tubes, along, bad),
                    Catch::Contains("max_contradicted"));
  CHECK_THROWS_WITH(autonomy::verifyOnTubes(v.snap.depth, v.snap.camera, v.T_world_cam, v.tubes, Eigen::Vector3d::Zero()),
                    Catch::Contains("along-wall direction"));
}
