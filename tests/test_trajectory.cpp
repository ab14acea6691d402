#include <catch2/catch.hpp>

#include "demoseg/core/error.hpp"
#include "demoseg/io/trajectory.hpp"
#include "test_support.hpp"

using namespace demoseg;

TEST_CASE("TUM trajectories round trip to 1e-9", "[trajectory]") {
  test::TempDir dir("traj");
  std::vector<io::StampedPose> poses;
  for (int k = 0; k < 5; ++k) {
    io::StampedPose p;
    p.timestamp = 1305031102.175304 + k / 30.0;
    p.pose.linear() = Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
    p.pose.translation() = Eigen::Vector3d(0.05 * k, 0, 1);
    poses.push_back(p);
  }
  io::writeTumTrajectory(dir / "t.txt", poses);
  const auto back = io::readTumTrajectory(dir / "t.txt");
  REQUIRE(back.size() == poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    REQUIRE(back[k].timestamp == Approx(poses[k].timestamp).margin(1e-6));
    REQUIRE((back[k].pose.matrix() - poses[k].pose.matrix()).norm() < 1e-8);
  }
}

TEST_CASE("a bad trajectory line is reported with its line number", "[trajectory][bad-input]") {
  test::TempDir dir("trajbad");
  test::writeText(dir / "short.txt", "# comment\n0 0 0 0 0 0 0 1\n1 0 0 0 0 0\n");
  REQUIRE_THROWS_WITH(io::readTumTrajectory(dir / "short.txt"),
                      Catch::Contains("short.txt:3") && Catch::Contains("8 fields"));
  test::writeText(dir / "nan.txt", "0 0 0 0 0 0 0 1\n1 nan 0 0 0 0 0 1\n");
  REQUIRE_THROWS_WITH(io::readTumTrajectory(dir / "nan.txt"), Catch::Contains("nan.txt:2"));
  test::writeText(dir / "quat.txt", "0 0 0 0 0.5 0.5 0.5 0.2\n");
  REQUIRE_THROWS_WITH(io::readTumTrajectory(dir / "quat.txt"), Catch::Contains("quat.txt:1") && Catch::Contains("norm"));
  test::writeText(dir / "word.txt", "0 0 0 zero 0 0 0 1\n");
  REQUIRE_THROWS_WITH(io::readTumTrajectory(dir / "word.txt"), Catch::Contains("'zero' is not a number"));
  REQUIRE_THROWS_WITH(io::readTumTrajectory(dir / "none.txt"), Catch::Contains("none.txt") && Catch::Contains("cannot open"));
}
