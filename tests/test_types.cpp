#include <catch2/catch.hpp>

#include "demoseg/core/error.hpp"
#include "demoseg/core/types.hpp"

using namespace demoseg;

TEST_CASE("a plane carried by a rigid motion still contains the carried points", "[types]") {
  const Plane p(Eigen::Vector3d(0.1, -0.2, -1.0), 1.5);
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.4, -0.1, 0.25);
  const Plane q = p.transformed(T);
  REQUIRE(q.normal().norm() == Approx(1.0));
  for (const Eigen::Vector3d& a : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(-1, 0.5, 2)}) {
    const Eigen::Vector3d on = p.project(a);
    REQUIRE(std::abs(p.signedDistance(on)) < 1e-12);
    REQUIRE(std::abs(q.signedDistance(T * on)) < 1e-12);
    // Signed distances are preserved by rigid motions.
    REQUIRE(q.signedDistance(T * a) == Approx(p.signedDistance(a)).margin(1e-12));
  }
}

TEST_CASE("orientedToward puts the viewpoint on the positive side", "[types]") {
  const Plane wall(Eigen::Vector3d(0, 0, 1), -1.0);  // z = 1, normal away from a camera at the origin
  REQUIRE(wall.signedDistance(Eigen::Vector3d::Zero()) < 0);
  const Plane o = wall.orientedToward(Eigen::Vector3d::Zero());
  REQUIRE(o.signedDistance(Eigen::Vector3d::Zero()) == Approx(1.0));
  REQUIRE(planeAngle(wall, o) == Approx(0.0).margin(1e-9));
}

TEST_CASE("a degenerate plane is rejected", "[types]") {
  REQUIRE_THROWS_AS(Plane(Eigen::Vector4d(0, 0, 0, 1)), ParameterError);
  REQUIRE_THROWS_AS(Plane(Eigen::Vector4d(NAN, 0, 1, 1)), ParameterError);
}

TEST_CASE("TUM pose round trip and quaternion checks", "[types]") {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(-1.1, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(1, -2, 3);
  const auto v = poseToTum(T);
  const Pose U = poseFromTum(v, "test");
  REQUIRE((U.matrix() - T.matrix()).norm() < 1e-12);
  REQUIRE_THROWS_WITH(poseFromTum({0, 0, 0, 0, 0, 0, 2}, "odometry.txt:4"),
                      Catch::Contains("odometry.txt:4") && Catch::Contains("norm 2"));
  REQUIRE_THROWS_WITH(poseFromTum({0, 0, NAN, 0, 0, 0, 1}, "x"), Catch::Contains("non-finite"));
}

TEST_CASE("camera intrinsics reject non-positive depth scale", "[types]") {
  CameraIntrinsics c;
  c.depth_scale = 0;
  REQUIRE_THROWS_WITH(c.validate("camera.json"), Catch::Contains("camera.json") && Catch::Contains("depth_scale"));
  c.depth_scale = 5000;
  c.fx = -1;
  REQUIRE_THROWS_AS(c.validate("x"), ParameterError);
}
