#include <catch2/catch.hpp>

#include <algorithm>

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

TEST_CASE("ICP corrects the wall's normal on surface readings: the voxel centroids' bias goes, the slide along the wall stays", "[registration]") {
  const auto ds = io::Dataset::open(test::mockup30());
  const auto f0 = ds.frame<pcl::PointXYZ>(0);
  const ScanView ref = prepareScan(*f0.cloud, ds.camera(), {}, f0.odometry);
  // The surface readings are readings of the level image (not voxel centroids between two surfaces).
  REQUIRE(ref.icp_points.size() > 5000);
  std::size_t on_grid = 0;
  for (const auto& x : ref.icp_points)
    on_grid += std::find(ref.level_points.begin(), ref.level_points.end(), x) != ref.level_points.end();
  CHECK(on_grid == ref.icp_points.size());
  ScanParams bad;
  bad.icp_source_step = 0;
  REQUIRE_THROWS_WITH(prepareScan(*f0.cloud, ds.camera(), bad), Catch::Contains("icp_source_step"));

  // Carry the true frame-0 plane with the refined pose of every later frame and measure its signed offset
  // from the true plane in that frame, at the wall's centre; and the pose's slide along the wall. Without
  // the readings (samples only), a voxel that straddles a tube's foot has its centroid a few mm in front of
  // the wall, and the mean offset over these 29 frames is about +0.2 mm. The random part is about
  // sigma(1.6 m) / sqrt(7,600 readings) ~ 0.05 mm a frame, ~0.01 mm for the mean, so 0.1 mm separates the two.
  auto refiner = makeRefiner("projective-icp");
  refiner->setTarget(ref);
  const Plane truth0 = ds.scene()->plane->transformed(f0.true_pose->inverse());
  double bias_with = 0, bias_without = 0, slide_with = 0, slide_without = 0;
  int n = 0;
  for (std::size_t k = 1; k < ds.size(); ++k) {
    const auto fk = ds.frame<pcl::PointXYZ>(k);
    ScanView cur = prepareScan(*fk.cloud, ds.camera(), {}, fk.odometry);
    const Pose init = f0.odometry.inverse() * fk.odometry;
    const RefineResult with = refiner->refine(cur, ref, init, nullptr);
    cur.icp_points.clear();
    const RefineResult without = refiner->refine(cur, ref, init, nullptr);
    REQUIRE(with.converged);
    REQUIRE(without.converged);
    const Pose truth = f0.true_pose->inverse() * *fk.true_pose;  // T_0_k
    const Plane true_k = truth0.transformed(truth.inverse());
    const auto c = eval::wallCentre(cur, *ds.labels(k), true_k);
    REQUIRE(c);
    bias_with += truth0.transformed(with.T_target_source.inverse()).signedDistance(true_k.project(*c));
    bias_without += truth0.transformed(without.T_target_source.inverse()).signedDistance(true_k.project(*c));
    // Where each pose puts the wall's centre against where it is, along the wall (frame 0): the slide.
    const auto slide = [&](const Pose& T) {
      const Eigen::Vector3d d = T * *c - truth * *c;
      return (d - d.dot(truth0.normal()) * truth0.normal()).norm();
    };
    slide_with += slide(with.T_target_source);
    slide_without += slide(without.T_target_source);
    ++n;
  }
  bias_with /= n;
  bias_without /= n;
  slide_with /= n;
  slide_without /= n;
  INFO("mean offset with readings " << 1e3 * bias_with << " mm, samples only " << 1e3 * bias_without
                                    << " mm; mean slide " << 1e3 * slide_with << " mm, samples only " << 1e3 * slide_without << " mm");
  CHECK(bias_without > 1.5e-4);  // the trap is really there
  CHECK(std::abs(bias_with) < 1e-4);
  // The readings alone hold the slide less well (the reason the samples stay the source): the correction
  // must not give back what the samples hold. 0.1 mm is a fifth of the mean pose error.
  CHECK(slide_with < slide_without + 1e-4);
}
