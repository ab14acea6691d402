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
