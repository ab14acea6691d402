#include <catch2/catch.hpp>
#include <random>

#include "demoseg/core/error.hpp"
#include "demoseg/eval/metrics.hpp"
#include "demoseg/registration/preprocess.hpp"
#include "demoseg/segmentation/classify.hpp"
#include "demoseg/segmentation/propagator.hpp"
#include "seg_support.hpp"

using namespace demoseg;

namespace {

struct Run {
  io::Dataset ds = io::Dataset::open(test::mockup30());
  Propagator prop{variantParams("odom-refined")};
  FrameResult feed(std::size_t k, const pcl::PointCloud<pcl::PointXYZ>* cloud = nullptr, const Pose* odom = nullptr) {
    const auto f = ds.frame<pcl::PointXYZ>(k);
    return prop.process(cloud ? *cloud : *f.cloud, ds.camera(), odom ? *odom : f.odometry, f.timestamp);
  }
  // Plane displacement against the exact truth in frame k's camera.
  eval::PlaneDisplacement planeError(std::size_t k, const FrameResult& r) {
    const Pose T = ds.truePose(k)->inverse();
    const Plane truth = ds.scene()->plane->transformed(T);
    const auto f = ds.frame<pcl::PointXYZ>(k);
    const ScanView v = prepareScan(*f.cloud, ds.camera());
    return eval::planeDisplacement(r.plane, truth, *eval::wallCentre(v, *ds.labels(k), truth));
  }
};

void requireGoodPlane(Run& run, std::size_t k, const FrameResult& r) {
  const auto e = run.planeError(k, r);
  INFO("frame " << k << " status " << toString(r.status) << " (" << r.message << "): " << e.angle_deg << " deg, "
                << e.offset_m * 1000 << " mm");
  REQUIRE(r.status != FrameStatus::Lost);
  REQUIRE(e.angle_deg < 0.3);
  REQUIRE(e.offset_m < 0.002);
}

}  // namespace

TEST_CASE("frames with 30 % of their readings missing are still segmented", "[robustness]") {
  Run run;
  std::mt19937_64 rng(9);
  for (std::size_t k = 0; k < 6; ++k) {
    auto cloud = *run.ds.frame<pcl::PointXYZ>(k).cloud;
    // Half as random dropouts, half as one burst (a dusty patch of the sensor).
    for (auto& p : cloud) if (std::uniform_real_distribution<double>(0, 1)(rng) < 0.15) p.z = NAN;
    for (int v = 100; v < 100 + 200; ++v)
      for (int u = 200; u < 200 + 230; ++u) cloud.at(u, v).z = NAN;
    const FrameResult r = run.feed(k, &cloud);
    requireGoodPlane(run, k, r);
  }
}

TEST_CASE("a frame with no valid points is lost, says why, and the next frame recovers", "[robustness]") {
  Run run;
  run.feed(0);
  const pcl::PointCloud<pcl::PointXYZ> empty(640, 480, pcl::PointXYZ(NAN, NAN, NAN));
  const FrameResult r = run.feed(1, &empty);
  REQUIRE(r.status == FrameStatus::Lost);
  REQUIRE_THAT(r.message, Catch::Contains("valid depth readings"));
  requireGoodPlane(run, 2, run.feed(2));
  // A first frame with nothing in it cannot find the wall: an error, not a made-up plane.
  Propagator fresh;
  REQUIRE_THROWS_AS(fresh.process(empty, test::kinect()), DataError);
}

TEST_CASE("odometry jumps of 10 cm or 5 degrees do not produce a wrong plane", "[robustness]") {
  for (int kind = 0; kind < 3; ++kind) {
    Run run;
    run.feed(0);
    Pose jump = Pose::Identity();
    if (kind == 0) jump.translation() = Eigen::Vector3d(0.10, 0, 0);   // along the wall
    if (kind == 1) jump.translation() = Eigen::Vector3d(0, 0, 0.10);   // toward the wall
    if (kind == 2) jump.linear() = Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    for (std::size_t k = 1; k < 6; ++k) {
      const Pose odom = run.ds.odometry(k) * (k >= 3 ? jump : Pose::Identity());
      const FrameResult r = run.feed(k, nullptr, &odom);
      INFO("jump kind " << kind << " frame " << k);
      if (r.status == FrameStatus::Lost) continue;  // flagged: acceptable, the last good state is kept
      requireGoodPlane(run, k, r);
    }
  }
}

TEST_CASE("identical consecutive frames give the same pose and plane", "[robustness]") {
  Run run;
  run.feed(0);
  const FrameResult a = run.feed(1);
  const FrameResult b = run.feed(1);
  REQUIRE(b.status == FrameStatus::Ok);
  REQUIRE((a.pose.translation() - b.pose.translation()).norm() < 1e-4);
  REQUIRE(planeAngle(a.plane, b.plane) < 1e-4);
}

TEST_CASE("NaN coordinates anywhere in a point are treated as no reading", "[robustness]") {
  Run run;
  run.feed(0);
  auto cloud = *run.ds.frame<pcl::PointXYZ>(1).cloud;
  std::size_t i = 0;
  for (auto& p : cloud) {
    if (i % 7 == 0) p.x = NAN;        // z still finite: must not be used
    if (i % 11 == 0) p.y = INFINITY;
    ++i;
  }
  const FrameResult r = run.feed(1, &cloud);
  requireGoodPlane(run, 1, r);
  for (std::size_t j = 0; j < cloud.size(); j += 7) REQUIRE(r.labels.data[j] == kNoReading);
}

TEST_CASE("a frame that no longer overlaps the reference is lost, and later frames recover", "[robustness]") {
  Run run;
  run.feed(0);
  // The sensor now looks at something else: the frame's points moved 3 m sideways.
  auto cloud = *run.ds.frame<pcl::PointXYZ>(1).cloud;
  for (auto& p : cloud) p.x += 3.0f;
  const FrameResult r = run.feed(1, &cloud);
  REQUIRE(r.status == FrameStatus::Lost);
  REQUIRE_THAT(r.message, Catch::Contains("overlap") || Catch::Contains("fitness") || Catch::Contains("diverged"));
  requireGoodPlane(run, 2, run.feed(2));
}

TEST_CASE("a thread count below one is refused, naming the parameter", "[robustness]") {
  PropagatorParams p = variantParams("odom-refined");
  p.threads = 0;
  REQUIRE_THROWS_WITH(Propagator(p), Catch::Contains("PropagatorParams: threads"));
  const io::Dataset ds = io::Dataset::open(test::mockup30());
  const DepthImage depth = ds.depth(0);
  ScanParams sp;
  sp.threads = -1;
  REQUIRE_THROWS_WITH(prepareScan(depth, ds.camera(), sp), Catch::Contains("ScanParams: threads"));
  const ScanView view = prepareScan(depth, ds.camera());
  ClassifyParams cp;
  cp.threads = 0;
  REQUIRE_THROWS_WITH(classifyPoints(view, ds.scene()->plane->transformed(ds.truePose(0)->inverse()), nullptr, cp),
                      Catch::Contains("ClassifyParams: threads"));
}

TEST_CASE("two threads give the one-thread segmentation", "[robustness]") {
  // The parallel passes are per pixel or per row, with integer reductions, so the work is the same; only
  // summation order may change the floating-point sums (ICP's normal equations are not split), which cannot
  // move a plane by more than rounding.
  const io::Dataset ds = io::Dataset::open(test::mockup30());
  PropagatorParams p1 = variantParams("odom-refined"), p2 = p1;
  p2.threads = 2;
  Propagator a(p1), b(p2);
  for (std::size_t k = 0; k < 5; ++k) {
    const DepthImage d = ds.depth(k);
    const FrameResult r1 = a.process(d, ds.camera(), ds.odometry(k), ds.timestamp(k));
    const FrameResult r2 = b.process(d, ds.camera(), ds.odometry(k), ds.timestamp(k));
    INFO("frame " << k);
    REQUIRE(r1.status == r2.status);
    REQUIRE((r1.plane.coeffs - r2.plane.coeffs).norm() < 1e-9);
    REQUIRE(r1.labels.data.size() == r2.labels.data.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < r1.labels.data.size(); ++i) differ += r1.labels.data[i] != r2.labels.data[i];
    REQUIRE(differ == 0);
    REQUIRE(r1.obstacles.size() == r2.obstacles.size());
  }
}
