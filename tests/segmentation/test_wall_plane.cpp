#include <catch2/catch.hpp>

#include "demoseg/core/error.hpp"
#include "demoseg/registration/preprocess.hpp"
#include "demoseg/segmentation/wall_plane.hpp"
#include "seg_support.hpp"

using namespace demoseg;

TEST_CASE("the first-frame plane is the wall the robot faces, not the room wall that outnumbers it", "[wall]") {
  // A 60 x 40 cm wall 0.9 m away in front of a room wall 1.5 m behind it that fills the rest of the view:
  // after voxel downsampling the far wall has several times the samples of the near one.
  test::UnitScene s;
  s.planes.push_back({Plane(Eigen::Vector3d(0, 0, -1), 0.9), -0.3, 0.3, -0.2, 0.2});
  s.planes.push_back({Plane(Eigen::Vector3d(0, 0, -1), 2.4)});
  const auto cam = test::kinect();
  const ScanView view = prepareScan(s.render(cam, 1), cam);
  const WallPlaneResult r = detectWallPlane(view);
  std::size_t near = 0, far = 0;
  for (const auto& c : r.candidates) (c.distance_m < 1.5 ? near : far) = c.support;
  INFO("near wall samples " << near << ", far wall samples " << far);
  REQUIRE(far > near);  // the trap is really set
  REQUIRE(r.plane.d() == Approx(0.9).margin(0.002));
  REQUIRE(planeAngle(r.plane, s.planes[0].plane) < 0.2 * M_PI / 180);
  REQUIRE(r.plane.signedDistance(Eigen::Vector3d::Zero()) > 0);  // oriented toward the camera
  // The region spans the near wall (60 x 40 cm), not the room.
  REQUIRE(r.region.area() == Approx(0.24).epsilon(0.1));
}

TEST_CASE("the floor in front of the wall is not taken for the wall", "[wall]") {
  test::UnitScene s;
  s.planes.push_back({Plane(Eigen::Vector3d(0, 0, -1), 0.9), -1e9, 1e9, -1e9, 0.30});
  s.planes.push_back({Plane(Eigen::Vector3d(0, -1, 0), 0.30), -1e9, 1e9, -1e9, 1e9});  // floor 30 cm below
  const auto cam = test::kinect();
  const WallPlaneResult r = detectWallPlane(prepareScan(s.render(cam, 2), cam));
  REQUIRE(r.plane.d() == Approx(0.9).margin(0.002));
  REQUIRE(std::abs(r.plane.normal().z()) > 0.999);
}

TEST_CASE("a first frame with no dominant plane is a clear error", "[wall][bad-input]") {
  // A field of small tilted tiles at random depths: no plane covers the image centre.
  test::UnitScene s;
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int i = 0; i < 40; ++i) {
    const double x = 0.5 * U(rng), y = 0.35 * U(rng), z = 1.5 + 0.5 * U(rng);
    const Eigen::Vector3d n = Eigen::Vector3d(0.6 * U(rng), 0.6 * U(rng), -1).normalized();
    s.planes.push_back({Plane(n, -n.dot(Eigen::Vector3d(x, y, z))), x - 0.04, x + 0.04, y - 0.04, y + 0.04});
  }
  const auto cam = test::kinect();
  REQUIRE_THROWS_WITH(detectWallPlane(prepareScan(s.render(cam, 3), cam)), Catch::Contains("no dominant plane"));
  ScanView empty = prepareScan(pcl::PointCloud<pcl::PointXYZ>(640, 480, pcl::PointXYZ(NAN, NAN, NAN)), cam);
  REQUIRE_THROWS_AS(detectWallPlane(empty), DataError);
}

TEST_CASE("a predicted plane 6 mm and 0.3 deg off is re-fitted to an excavated face, not to its hole, tube or background", "[wall]") {
  // A face 0.7 m away, turned 10 deg, with a brick-sized hole whose floor is 3.5 cm behind it, a 2 cm tube
  // standing on it and a room wall 2 m back: what a dead-reckoned plane meets late in a demolition.
  const Eigen::Vector3d n = (Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d::UnitY()) * Eigen::Vector3d(0, 0, -1)).normalized();
  const Plane face(n, 0.7);
  const double hx0 = -0.10, hx1 = 0.05, hy0 = -0.05, hy1 = 0.10;  // the hole, by the hit point's x and y
  test::UnitScene s;
  s.planes.push_back({face, -0.35, hx0, -0.25, 0.25});
  s.planes.push_back({face, hx1, 0.35, -0.25, 0.25});
  s.planes.push_back({face, hx0, hx1, -0.25, hy0});
  s.planes.push_back({face, hx0, hx1, hy1, 0.25});
  s.planes.push_back({Plane(n, 0.735), hx0, hx1, hy0, hy1});  // the hole's floor
  s.planes.push_back({Plane(Eigen::Vector3d(0, 0, -1), 2.0)});
  const Eigen::Vector3d foot = face.project(Eigen::Vector3d(0.2, 0, 0.7));
  s.cylinders.push_back({foot + 0.02 * n, Eigen::Vector3d::UnitY(), 0.02, 0.5});
  const auto cam = test::kinect();
  const auto cloud = s.render(cam, 3);
  std::vector<Eigen::Vector3f> pts;
  for (const auto& p : cloud) pts.emplace_back(p.x, p.y, p.z);

  const Eigen::Vector3d centre = face.project(Eigen::Vector3d(0, 0, 0.7));
  const Pose off = Eigen::Translation3d(0.006 * n) * Eigen::AngleAxisd(0.3 * M_PI / 180, Eigen::Vector3d::UnitX());
  const Plane predicted = face.transformed(off);
  REQUIRE(std::abs(predicted.signedDistance(centre)) > 0.005);
  const auto refit = refitFacePlane(pts, predicted);
  REQUIRE(refit);
  // ~150k face readings with sigma(0.7 m) ~ 1 mm fix the plane to micrometres; what could move it is what
  // the 4 mm final band lets in: the tube's grazing flanks by its foot, a sliver. 0.2 mm and 0.02 deg are a
  // thirtieth of the prediction's error and under the registration's own (docs/segmentation.md).
  CHECK(std::abs(refit->signedDistance(centre)) < 2e-4);
  CHECK(planeAngle(*refit, face) * 180 / M_PI < 0.02);
  CHECK(refit->normal().dot(predicted.normal()) > 0);  // the prediction's orientation

  // A prediction beyond the search band finds no face (the hole floor and the tube do not stand in for it).
  CHECK_FALSE(refitFacePlane(pts, face.transformed(Pose(Eigen::Translation3d(0.05 * n)))));
  // Too few points: none.
  CHECK_FALSE(refitFacePlane(std::vector<Eigen::Vector3f>(100, Eigen::Vector3f(0, 0, 0.7)), predicted));
  FaceRefitParams bad;
  bad.min_band_m = 0;
  CHECK_THROWS_WITH(refitFacePlane(pts, predicted, bad), Catch::Contains("min_band_m"));
}
