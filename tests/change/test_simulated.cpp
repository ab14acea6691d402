// Accuracy against the simulator's ground truth (issue 5, item 5), with the true poses and scene.json's plane.
#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "demoseg/change/sequence.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/sim/simulate.hpp"
#include "test_support.hpp"

using namespace demoseg;
using namespace demoseg::change;

namespace {
nlohmann::json scene(const io::Dataset& ds) { return nlohmann::json::parse(ds.scene()->json); }

SequenceReport simulateAndRun(const std::string& scenario, int frames, const std::string& dir) {
  sim::SimulateParams sp;
  sp.scenario = scenario;
  sp.frames = frames;
  sp.seed = 3;
  sp.out = dir;
  sim::simulate(sp);
  const auto ds = io::Dataset::open(dir);
  const auto poses = datasetPoses(ds);
  return runSequence(ds, poses, *poses.plane_k[0], DiffParams{});
}
}  // namespace

namespace {
int bricksRemovedAt(const nlohmann::json& scene, std::size_t frame) {
  int n = 0;
  for (const auto& b : scene["bricks"])
    if (b["removed_at_frame"].is_number() && b["removed_at_frame"].get<std::size_t>() == frame) ++n;
  return n;
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

// The projector-shadow inference (docs/change.md) is what makes this hold: without it, 40-80 % of a brick
// was measured, because the IR projector 7.5 cm right of the camera cannot light the room seen through a
// 7 cm hole over a 33 px band of its 48 px width.
TEST_CASE("mockup: each step's demolished area is within 5 % of the removed bricks' front area", "[change][sim]") {
  test::TempDir dir("mockup");
  const auto rep = simulateAndRun("mockup", 8, dir.str());
  const auto ds = io::Dataset::open(dir.str());
  const auto j = scene(ds);
  int checked = 0;
  for (const auto& s : rep.steps) {
    const int bricks = bricksRemovedAt(j, s.after);
    const double truth = bricks * 0.07 * 0.045;
    INFO("step " << s.after << ": " << bricks << " bricks, truth " << truth * 1e4 << " cm^2, measured " << s.diff.area_m2 * 1e4);
    std::cout << "mockup step " << s.after << ": bricks " << bricks << " truth_cm2 " << truth * 1e4 << " area_cm2 "
              << s.diff.area_m2 * 1e4 << " cumulative " << s.progress.cumulative_fraction * 100 << " % time_ms "
              << s.diff.time_ms << "\n";
    if (bricks == 0) {
      CHECK(s.diff.area_m2 <= 1e-4);
      continue;
    }
    CHECK(s.diff.area_m2 == Approx(truth).epsilon(0.05));
    ++checked;
  }
  CHECK(checked > 0);
  CHECK(rep.initial_wall_area_m2 > 0.2);  // the wall is 73.5 x 40.5 cm = 0.30 m^2, partly behind tubes
}

// data/mockup30 (seed 1, 29 steps, true poses): the issue's target for every step. The rim weights are
// what made it hold (docs/change.md): a pixel without an after reading next to an intact one only counted
// 0, which lost a pixel row along every rim in a projector shadow or at a receding face (steps 1, 9 at
// -5.6, -6.3 %); a pixel without a before reading next to the background of an older hole counted whole.
TEST_CASE("mockup30: every step's area within 5 % of the removed bricks' front area", "[change][sim]") {
  const std::string dir = std::string(DEMOSEG_SOURCE_DIR) + "/data/mockup30";
  const auto ds = io::Dataset::open(dir);
  const auto poses = datasetPoses(ds);
  const auto rep = runSequence(ds, poses, *poses.plane_k[0], DiffParams{});
  const auto j = scene(ds);
  std::vector<double> err;
  for (const auto& s : rep.steps) {
    const int bricks = bricksRemovedAt(j, s.after);
    if (bricks == 0) continue;
    const double truth = bricks * 0.07 * 0.045, e = s.diff.area_m2 / truth - 1.0;
    std::cout << "mockup30 step " << s.after << ": truth_cm2 " << truth * 1e4 << " area_cm2 " << s.diff.area_m2 * 1e4
              << " error " << e * 100 << " %\n";
    INFO("step " << s.after << " error " << e * 100 << " %");
    CHECK(std::abs(e) <= 0.05);
    err.push_back(std::abs(e));
  }
  REQUIRE(err.size() >= 25);
  CHECK(median(err) <= 0.05);
}

TEST_CASE("volume-pair: concave within 10 %, the best method within 5 %, convex at or above", "[change][sim]") {
  test::TempDir dir("vpair");
  const auto rep = simulateAndRun("volume-pair", 2, dir.str());
  const auto ds = io::Dataset::open(dir.str());
  const double truth = scene(ds)["volume_pair"]["removed_volume_m3"].get<double>();
  REQUIRE(rep.steps.size() == 1);
  const auto& d = rep.steps[0].diff;
  std::cout << "volume-pair: truth_cm3 " << truth * 1e6 << " convex " << d.volume_convex_m3 * 1e6 << " concave "
            << d.volume_concave_m3 * 1e6 << " 2.5D " << d.volume_25d_m3 * 1e6 << " regions " << d.regions.size()
            << " time_ms " << d.time_ms << "\n";
  CHECK(d.volume_concave_m3 == Approx(truth).epsilon(0.10));
  const double best = std::min({std::abs(d.volume_concave_m3 - truth), std::abs(d.volume_convex_m3 - truth),
                                std::abs(d.volume_25d_m3 - truth)});
  CHECK(best <= 0.05 * truth);
  CHECK(d.volume_convex_m3 >= 0.95 * truth);
}

namespace {
struct VolumeErrors {
  std::vector<double> concave, d25, convex_signed;
};
VolumeErrors excavationErrors(const SequenceReport& rep, const nlohmann::json& j, const std::string& tag) {
  VolumeErrors e;
  for (const auto& s : rep.steps) {
    // The truth is the volume dug where both frames look (the simulator integrates the height-field change
    // over the nodes inside both cameras' frusta): a crater or the trench's far end outside either view is
    // in no point of the two clouds. The whole step's volume is printed beside it.
    double truth = 0, whole = 0;
    for (const auto& st : j["steps"])
      if (st["frame"].get<std::size_t>() == s.after) {
        whole = st["removed_volume_m3"].get<double>();
        truth = s.before + 1 == s.after && st.contains("removed_volume_in_view_m3") ? st["removed_volume_in_view_m3"].get<double>() : whole;
      }
    std::cout << tag << " step " << s.after << ": truth_cm3 " << truth * 1e6 << " (whole step " << whole * 1e6 << ") convex " << s.diff.volume_convex_m3 * 1e6
              << " concave " << s.diff.volume_concave_m3 * 1e6 << " 2.5D " << s.diff.volume_25d_m3 * 1e6 << "\n";
    if (truth <= 0) continue;
    e.concave.push_back(std::abs(s.diff.volume_concave_m3 - truth) / truth);
    e.d25.push_back(std::abs(s.diff.volume_25d_m3 - truth) / truth);
    e.convex_signed.push_back((s.diff.volume_convex_m3 - truth) / truth);
  }
  return e;
}
double worst(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }
}  // namespace

// Two effects made this fail before (median errors 17 % concave, 19 % 2.5D): a dig thins out below the
// 6 mm see-through tolerance over the outer 30 % of its radius (12-25 % of its volume), and the tubes
// cross most digs where they are deepest. The 2.5D footprint now grows into the margin while it is
// significantly deeper, and cells behind obstacles are interpolated (docs/change.md).
TEST_CASE("excavation: the best method's median error is within 5 %, 15 % at worst", "[change][sim]") {
  test::TempDir dir("excav");
  const auto rep = simulateAndRun("excavation", 6, dir.str());
  const auto ds = io::Dataset::open(dir.str());
  const auto e = excavationErrors(rep, scene(ds), "excavation");
  REQUIRE(!e.d25.empty());
  std::cout << "excavation median errors: concave " << median(e.concave) << " 2.5D " << median(e.d25) << "; worst "
            << worst(e.concave) << " / " << worst(e.d25) << "\n";
  const bool concave_best = median(e.concave) <= median(e.d25);
  CHECK(std::min(median(e.concave), median(e.d25)) <= 0.05);
  CHECK((concave_best ? worst(e.concave) : worst(e.d25)) <= 0.15);
  CHECK(median(e.concave) <= 0.10);
  for (double c : e.convex_signed) CHECK(c >= 0.0);
}

TEST_CASE("an unchanged simulated pair has at most 1 cm^2 of false area", "[change][sim]") {
  test::TempDir dir("still");
  sim::SimulateParams sp;
  sp.scenario = "volume-pair";
  sp.frames = 2;
  sp.seed = 5;
  sp.out = dir.str();
  sim::simulate(sp);
  const auto ds = io::Dataset::open(dir.str());
  const auto poses = datasetPoses(ds);
  // Frame 0 against itself re-read is trivial; the two noisy snapshots of one scene are frame 0 of two seeds.
  test::TempDir dir2("still2");
  sp.seed = 6;
  sp.out = dir2.str();
  sim::simulate(sp);
  const auto ds2 = io::Dataset::open(dir2.str());
  DiffInput<pcl::PointXYZ> in{ds.frame<pcl::PointXYZ>(0).cloud, ds2.frame<pcl::PointXYZ>(0).cloud, Pose::Identity(),
                              *poses.plane_k[0]};
  const auto r = ChangeDetector().run(in);
  std::cout << "unchanged pair: false area cm2 " << r.area_m2 * 1e4 << "\n";
  CHECK(r.area_m2 <= 1e-4);
}

TEST_CASE("the segment JSON reader places poses and planes by frame index", "[change][io]") {
  test::TempDir dir("segjson");
  test::writeText(dir / "seg.json", R"({"variant":"refined","frames":[
    {"index":0,"status":"ok","plane":[0,0,-1,1],"pose":[0,0,0,0,0,0,1]},
    {"index":1,"status":"ok","plane":[0,0,1,-0.9],"pose":[0.1,0,0.05,0,0.0436194,0,0.9990482]}]})");
  const auto p = readSegmentPoses(dir / "seg.json");
  REQUIRE(p.T_0_k.size() == 2);
  CHECK(p.T_0_k[1].translation().isApprox(Eigen::Vector3d(0.1, 0, 0.05)));
  CHECK(std::abs(Eigen::AngleAxisd(p.T_0_k[1].linear()).angle() - 5.0 * M_PI / 180.0) < 1e-6);
  REQUIRE(p.plane_k[1]);
  CHECK(p.plane_k[1]->coeffs.isApprox(Eigen::Vector4d(0, 0, -1, 0.9)));  // re-oriented toward the camera
  test::writeText(dir / "bad.json", R"({"frames":[{"index":0,"pose":[1,2,3]}]})");
  CHECK_THROWS_WITH(readSegmentPoses(dir / "bad.json"), Catch::Contains("bad.json") && Catch::Contains("7 numbers"));
  CHECK_THROWS_AS(readSegmentPoses(dir / "missing.json"), IoError);
}

// The issue's condition: the propagator's estimated poses (odom-refined, as `demoseg segment` gives them),
// 12 frames, against the simulator's removed volume of every step. Targets are the issue's own: the best
// method's median within 5 % and its worst within 15 %, the concave median within 10 %, convex at or above.
// Before the re-levelling (docs/change.md) the relative pose error along the view (up to 1.4 mm on digs
// ~1 cm deep) failed them: seed 2 2.5D 7.1 % median, concave 6.9 %; seed 5 2.5D 5.4 %, concave 7.1 %.
// Against the whole step's volume seed 1 missed the median (2.5D 5.8 %): 0-5 % of a step's volume is dug
// outside one of the two frames (a crater past the image edge, the trench's far end), which no diff sees.
// Against the volume in both views (excavationErrors): 2.5D medians 2.4 / 2.0 / 3.5 %, worst -7.5 / -10.9 /
// -8.3 %; concave 4.2 / 3.0 / 4.6 %, worst -10.8 / -14.0 / -10.5 % (seeds 1, 2, 5; docs/change.md).
TEST_CASE("excavation with estimated poses: best method median within 5 %, worst within 15 %, concave within 10 %", "[change][sim][estimated]") {
  for (const std::uint64_t seed : {1u, 2u, 5u}) {
    test::TempDir dir("excav_est" + std::to_string(seed));
    sim::SimulateParams sp;
    sp.scenario = "excavation";
    sp.frames = 12;
    sp.seed = seed;
    sp.out = dir.str();
    sim::simulate(sp);
    const auto ds = io::Dataset::open(dir.str());
    const auto est = propagatedPoses(ds, "odom-refined");
    const auto rep = runSequence(ds, est, *est.plane_k[0], DiffParams{});
    const auto e = excavationErrors(rep, scene(ds), "excavation estimated poses seed " + std::to_string(seed));
    INFO("seed " << seed << ": median concave " << median(e.concave) << " 2.5D " << median(e.d25) << "; worst "
                 << worst(e.concave) << " / " << worst(e.d25));
    REQUIRE(e.d25.size() >= 10);
    const bool concave_best = median(e.concave) <= median(e.d25);
    CHECK(std::min(median(e.concave), median(e.d25)) <= 0.05);
    CHECK((concave_best ? worst(e.concave) : worst(e.d25)) <= 0.15);
    CHECK(median(e.concave) <= 0.10);
    for (double c : e.convex_signed) CHECK(c >= 0.0);
  }
}
