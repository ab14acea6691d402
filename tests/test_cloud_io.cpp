#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>

#include <pcl/point_types.h>

#include "demoseg/core/error.hpp"
#include "demoseg/io/cloud_io.hpp"
#include "test_support.hpp"

using namespace demoseg;
namespace fs = std::filesystem;

TEST_CASE("the real table-mug PCD (binary_compressed) loads with PCL's published point counts", "[cloud_io][real]") {
  DEMOSEG_REQUIRE_SHARED("pcl-table-mug/table_scene_mug_stereo_textured.pcd");
  const auto cloud = io::loadCloud<pcl::PointXYZRGB>(test::sharedData("pcl-table-mug/table_scene_mug_stereo_textured.pcd"));
  // PCL's cylinder tutorial: "PointCloud has: 307200 data points", and 139897 after z in [0, 1.5] without NaNs.
  REQUIRE(cloud->size() == 307200);
  REQUIRE(cloud->isOrganized());
  std::size_t kept = 0;
  for (const auto& p : *cloud) kept += std::isfinite(p.x) && p.z >= 0 && p.z <= 1.5;
  REQUIRE(kept == 139897);
}

TEST_CASE("the real sac_plane ASCII PCD loads all 3283 points", "[cloud_io][real]") {
  DEMOSEG_REQUIRE_SHARED("pcl-sac-plane/sac_plane_test.pcd");
  const auto cloud = io::loadCloud<pcl::PointXYZ>(test::sharedData("pcl-sac-plane/sac_plane_test.pcd"));
  REQUIRE(cloud->size() == 3283);
}

TEST_CASE("PCD and PLY round trips", "[cloud_io]") {
  test::TempDir dir("cloud");
  pcl::PointCloud<pcl::PointXYZRGB> c;
  for (int i = 0; i < 100; ++i) {
    pcl::PointXYZRGB p;
    p.x = 0.01f * i;
    p.y = -0.02f * i;
    p.z = 1.0f + 0.001f * i;
    p.r = static_cast<std::uint8_t>(i);
    p.g = 2;
    p.b = 3;
    c.push_back(p);
  }
  for (const char* name : {"c.pcd", "c.ply"}) {
    io::saveCloud(dir / name, c);
    const auto back = io::loadCloud<pcl::PointXYZRGB>(dir / name);
    REQUIRE(back->size() == 100);
    REQUIRE(back->points[42].y == Approx(-0.84f));
    REQUIRE(back->points[42].r == 42);
  }
}

TEST_CASE("damaged point-cloud files are errors naming the file", "[cloud_io][bad-input]") {
  test::TempDir dir("cloudbad");
  pcl::PointCloud<pcl::PointXYZ> c;
  for (int i = 0; i < 1000; ++i) c.push_back(pcl::PointXYZ(0.001f * i, 0, 1));
  io::saveCloud(dir / "c.pcd", c);
  io::saveCloud(dir / "c.ply", c);

  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "missing.pcd"), Catch::Contains("missing.pcd") && Catch::Contains("no such file"));
  test::writeText(dir / "c.xyz", "1 2 3\n");
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "c.xyz"), Catch::Contains("unknown point-cloud format"));
  test::writeText(dir / "garbage.pcd", "this is not a point cloud\n");
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "garbage.pcd"), Catch::Contains("garbage.pcd") && Catch::Contains("DATA"));

  fs::copy_file(dir / "c.pcd", dir / "t.pcd");
  fs::resize_file(dir / "t.pcd", fs::file_size(dir / "t.pcd") - 100);
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "t.pcd"), Catch::Contains("t.pcd") && Catch::Contains("truncated"));
  fs::copy_file(dir / "c.ply", dir / "t.ply");
  fs::resize_file(dir / "t.ply", fs::file_size(dir / "t.ply") - 100);
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "t.ply"), Catch::Contains("t.ply") && Catch::Contains("truncated"));

  test::writeText(dir / "ascii.pcd",
                  "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 5\nHEIGHT 1\nPOINTS 5\n"
                  "DATA ascii\n1 2 3\n4 5 6\n");
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "ascii.pcd"), Catch::Contains("5 points") && Catch::Contains("2 rows"));
  test::writeText(dir / "noxyz.pcd",
                  "VERSION .7\nFIELDS intensity\nSIZE 4\nTYPE F\nCOUNT 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1\n2\n");
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "noxyz.pcd"), Catch::Contains("no 'x' field"));

  // A compressed PCD cut short (the real file's layout).
  if (test::haveSharedData("pcl-table-mug/table_scene_mug_stereo_textured.pcd")) {
    fs::copy_file(test::sharedData("pcl-table-mug/table_scene_mug_stereo_textured.pcd"), dir / "mug.pcd");
    fs::resize_file(dir / "mug.pcd", 500000);
    REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "mug.pcd"), Catch::Contains("mug.pcd") && Catch::Contains("truncated"));
  }
}
