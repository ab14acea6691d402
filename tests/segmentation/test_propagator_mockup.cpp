#include <catch2/catch.hpp>
#include <filesystem>

#include "demoseg/eval/benchmark.hpp"
#include "demoseg/segmentation/result_json.hpp"
#include "demoseg/sim/simulate.hpp"
#include "seg_support.hpp"
#include "test_support.hpp"

using namespace demoseg;

namespace {
const eval::VariantScore& score(const std::string& variant) {
  static std::map<std::string, eval::VariantScore> cache;
  auto it = cache.find(variant);
  if (it == cache.end()) {
    eval::BenchOptions o;
    o.ransac_truth = false;
    it = cache.emplace(variant, eval::runVariant(io::Dataset::open(test::mockup30()), variant, o)).first;
  }
  return it->second;
}
}  // namespace

TEST_CASE("refined odometry-IA meets the paper-derived targets on data/mockup30", "[propagator][mockup]") {
  const auto& s = score("odom-refined");
  INFO("seg " << s.seg_index_pct.mean << " %, angle " << s.angle_deg.mean << " deg, offset " << s.offset_mm.mean
              << " mm, pose " << s.pose_err_mm.mean << " mm / " << s.pose_err_deg.mean << " deg, worst excess over odometry "
              << s.worst_pose_excess_mm << " mm, errors " << s.errors);
  REQUIRE(s.frames.size() == 30);
  REQUIRE(s.lost == 0);
  REQUIRE(s.errors == 0);
  REQUIRE(s.seg_index_pct.mean <= 0.1);
  REQUIRE(s.angle_deg.mean <= 0.3);
  REQUIRE(s.offset_mm.mean <= 2.0);
  REQUIRE(s.pose_err_mm.mean <= 5.0);
  REQUIRE(s.pose_err_deg.mean <= 0.3);
  REQUIRE(s.worst_pose_excess_mm <= 2.0);
}

TEST_CASE("naive registration without feedback accumulates error that the refined variant does not", "[propagator][mockup]") {
  const auto& naive = score("odom-naive-nofeedback");
  const auto& refined = score("odom-refined");
  // The paper's finding (Table 1, Fig. 9): chaining frame-to-frame registrations drifts.
  INFO("pose error: naive " << naive.pose_err_mm.mean << " mm, refined " << refined.pose_err_mm.mean << " mm");
  REQUIRE(naive.pose_err_mm.mean > refined.pose_err_mm.mean);
  REQUIRE(naive.frames.back().pose_err_mm > naive.frames[1].pose_err_mm);
}

TEST_CASE("naive registration with obstacle-plane feedback resets the plane on the matched tubes", "[propagator][mockup]") {
  const auto& s = score("odom-naive");
  INFO("feedback on " << s.feedback << " frames; seg " << s.seg_index_pct.mean << " %, offset " << s.offset_mm.mean << " mm");
  REQUIRE(s.feedback >= 20);  // four tubes are in view of every snapshot
  REQUIRE(s.errors == 0);
  REQUIRE(s.seg_index_pct.mean <= 0.1);
  REQUIRE(s.offset_mm.mean <= 2.0);
}

TEST_CASE("the propagator is deterministic for a given seed", "[propagator]") {
  const auto ds = io::Dataset::open(test::mockup30());
  auto run = [&] {
    Propagator prop(variantParams("odom-naive"));
    std::vector<FrameResult> out;
    for (std::size_t k = 0; k < 4; ++k) {
      const auto f = ds.frame<pcl::PointXYZ>(k);
      out.push_back(prop.process(*f.cloud, ds.camera(), f.odometry, f.timestamp));
    }
    return out;
  };
  const auto a = run(), b = run();
  for (std::size_t k = 0; k < a.size(); ++k) {
    REQUIRE(a[k].plane.coeffs == b[k].plane.coeffs);
    REQUIRE(a[k].pose.matrix() == b[k].pose.matrix());
    REQUIRE(a[k].labels.data == b[k].labels.data);
    REQUIRE(obstaclesToJson(a[k].obstacles) == obstaclesToJson(b[k].obstacles));
  }
}

TEST_CASE("on an excavated wall with no dominant plane left, the refined variant keeps the segmentation", "[propagator][excavation]") {
  test::TempDir dir("excavation");
  sim::SimulateParams sp;
  sp.scenario = "excavation";
  sp.frames = 12;
  sp.seed = 1;
  sp.out = dir / "exc";
  sim::simulate(sp);
  eval::BenchOptions o;
  const auto s = eval::runVariant(io::Dataset::open(sp.out), "odom-refined", o);
  INFO("seg " << s.seg_index_pct.mean << " % (max " << s.seg_index_pct.max << "), lost " << s.lost << ", RANSAC-GT angle "
              << s.ransac_angle_deg.mean << " deg");
  REQUIRE(s.lost == 0);
  REQUIRE(s.seg_index_pct.mean <= 0.5);
  // The paper's RANSAC ground truth no longer finds the intact plane on the excavated frames.
  REQUIRE(s.ransac_angle_deg.max > 1.0);
}
