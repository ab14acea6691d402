#include <catch2/catch.hpp>

#include "demoseg/core/error.hpp"
#include "demoseg/eval/metrics.hpp"
#include "demoseg/registration/preprocess.hpp"
#include "demoseg/registration/registration.hpp"
#include "seg_support.hpp"

using namespace demoseg;

namespace {
struct Pair {
  ScanView ref, cur;
  Pose truth, odom;  // T_ref_cur
};
Pair loadPair(const io::Dataset& ds, std::size_t a, std::size_t b) {
  const auto fa = ds.frame<pcl::PointXYZ>(a), fb = ds.frame<pcl::PointXYZ>(b);
  Pair p{prepareScan(*fa.cloud, ds.camera(), {}, fa.odometry), prepareScan(*fb.cloud, ds.camera(), {}, fb.odometry),
         fa.true_pose->inverse() * *fb.true_pose, fa.odometry.inverse() * fb.odometry};
  return p;
}
}  // namespace

TEST_CASE("the registries list every aligner and refiner and reject unknown names", "[registration]") {
  const auto a = initialAlignerNames();
  REQUIRE(std::find(a.begin(), a.end(), "odometry") != a.end());
  REQUIRE(std::find(a.begin(), a.end(), "sac-ia-narf") != a.end());
  REQUIRE(std::find(a.begin(), a.end(), "identity") != a.end());
  REQUIRE_THROWS_WITH(makeRefiner("magic"), Catch::Contains("unknown refiner 'magic'") && Catch::Contains("pcl-icp"));
  registerInitialAligner("test-identity", [](const RegistrationParams& p) { return makeInitialAligner("identity", p); });
  REQUIRE(makeInitialAligner("test-identity")->name() == "identity");
}

TEST_CASE("ICP with the odometry prior is never worse than the odometry it starts from", "[registration]") {
  const auto ds = io::Dataset::open(test::mockup30());
  RegistrationParams params;
  auto icp = makeRefiner("projective-icp", params);
  auto pcl_icp = makeRefiner("pcl-icp", params);
  double ours_sum = 0, odom_sum = 0, pcl_sum = 0;
  for (std::size_t k = 1; k <= 6; ++k) {
    const Pair p = loadPair(ds, 0, k);
    const PosePrior prior = odometryPrior(p.odom, params);
    const RefineResult r = icp->refine(p.cur, p.ref, p.odom, &prior);
    const RefineResult q = pcl_icp->refine(p.cur, p.ref, p.odom, nullptr);
    const double ours = eval::poseError(r.T_target_source, p.truth).translation_m;
    const double odom = eval::poseError(p.odom, p.truth).translation_m;
    const double ref = eval::poseError(q.T_target_source, p.truth).translation_m;
    INFO("frame " << k << ": ours " << ours * 1000 << " mm, odometry " << odom * 1000 << " mm, pcl-icp " << ref * 1000 << " mm");
    CHECK(ours <= odom + 0.002);  // the bound: never more than 2 mm above the odometry
    CHECK(r.converged);
    CHECK(r.inlier_fraction > 0.5);
    ours_sum += ours;
    odom_sum += odom;
    pcl_sum += ref;
  }
  INFO("mean: ours " << ours_sum / 6 * 1000 << " mm, odometry " << odom_sum / 6 * 1000 << " mm, pcl-icp " << pcl_sum / 6 * 1000 << " mm");
  REQUIRE(ours_sum < odom_sum);
  // PCL's point-to-point ICP slides along the wall (the measurement); ours must beat it.
  REQUIRE(ours_sum < pcl_sum);
}

TEST_CASE("SAC-IA over NARF gives a usable initial alignment between neighbouring snapshots", "[registration]") {
  const auto ds = io::Dataset::open(test::mockup30());
  const Pair p = loadPair(ds, 0, 1);
  auto sac = makeInitialAligner("sac-ia-narf");
  const AlignResult a = sac->align(p.cur, p.ref);
  REQUIRE(a.ok);
  REQUIRE(a.T_target_source.matrix().allFinite());
  auto icp = makeRefiner("projective-icp");
  const RefineResult r = icp->refine(p.cur, p.ref, a.T_target_source, nullptr);
  const auto e = eval::poseError(r.T_target_source, p.truth);
  INFO("SAC-IA + ICP: " << e.translation_m * 1000 << " mm, " << e.rotation_deg << " deg");
  // Without odometry the slide along the wall is held by the tubes alone: centimetres, not decimetres.
  REQUIRE(e.translation_m < 0.03);
  REQUIRE(e.rotation_deg < 1.0);
}
