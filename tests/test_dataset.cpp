#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>

#include <pcl/point_types.h>

#include "demoseg/core/error.hpp"
#include "demoseg/io/backproject.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/io/png.hpp"
#include "test_support.hpp"

using namespace demoseg;
namespace fs = std::filesystem;

namespace {

CameraIntrinsics smallCamera() { return CameraIntrinsics{64, 48, 58.0, 58.0, 31.5, 23.5, 5000.0}; }

// Depth of the plane z = z0 + slope * x seen through `cam` (ray (u-cx)/fx, (v-cy)/fy, 1).
DepthImage planeDepth(const CameraIntrinsics& cam, double z0, double slope) {
  DepthImage d(cam.width, cam.height);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const double z = z0 / (1.0 - slope * (u - cam.cx) / cam.fx);
      d.at(u, v) = (u + v) % 11 == 0 ? 0 : static_cast<std::uint16_t>(std::lround(z * cam.depth_scale));
    }
  return d;
}

void writeSmallDataset(const std::string& dir, int frames) {
  io::DatasetWriter w(dir, smallCamera());
  for (int k = 0; k < frames; ++k) {
    Pose odo = Pose::Identity();
    odo.translation().x() = 0.05 * k;
    Pose truth = odo;
    truth.translation().y() = 0.001 * k;
    RgbImage rgb(64, 48, 3, static_cast<std::uint8_t>(10 * k));
    LabelImage labels(64, 48, 1, kWall);
    const DepthImage d = planeDepth(smallCamera(), 1.0 + 0.1 * k, 0.2);
    w.writeFrame(k / 30.0, d, odo, &rgb, &labels, &truth);
  }
  w.writeScene(R"({"plane":[0,0,-2,2],"obstacles":[{"type":"cylinder","point":[0,0,1],"direction":[0,2,0],)"
               R"("radius":0.02,"length":0.4}]})");
  w.finish();
}

}  // namespace

TEST_CASE("a written dataset reads back as organized metric clouds with its ground truth", "[dataset]") {
  test::TempDir dir("ds");
  writeSmallDataset(dir.str(), 3);
  const auto ds = io::Dataset::open(dir.str());
  REQUIRE(ds.format() == io::Dataset::Format::Demoseg);
  REQUIRE(ds.size() == 3);
  REQUIRE(ds.hasOdometry());
  REQUIRE(ds.hasGroundTruth());
  REQUIRE(ds.hasLabels());
  REQUIRE(ds.camera().fx == 58.0);
  REQUIRE(ds.scene());
  REQUIRE(ds.scene()->plane->normal().z() == Approx(-1.0));
  REQUIRE(ds.scene()->cylinders.size() == 1);
  REQUIRE(ds.scene()->cylinders[0].direction.y() == Approx(1.0));

  const auto f = ds.frame<pcl::PointXYZRGB>(2);
  REQUIRE(f.cloud->isOrganized());
  REQUIRE(f.cloud->width == 64);
  REQUIRE_FALSE(f.cloud->is_dense);
  REQUIRE(f.odometry.translation().x() == Approx(0.10));
  REQUIRE(f.true_pose->translation().y() == Approx(0.002));
  REQUIRE(f.timestamp == Approx(2 / 30.0).margin(1e-6));
  std::size_t nan = 0;
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      const auto& p = f.cloud->at(u, v);
      if ((u + v) % 11 == 0) {
        REQUIRE(std::isnan(p.z));
        ++nan;
        continue;
      }
      // Every point lies on z = 1.2 + 0.2 x, up to the depth quantization of 1/5000 m.
      REQUIRE(std::abs(p.z - (1.2 + 0.2 * p.x)) < 2.0 / 5000.0);
      REQUIRE(p.g == 20);
    }
  REQUIRE(nan > 0);
}

TEST_CASE("the tilted plane in a frame back-projects to the right metric geometry for XYZ points", "[dataset]") {
  const auto cam = smallCamera();
  const auto cloud = io::backproject<pcl::PointXYZ>(planeDepth(cam, 2.0, 0.0), cam);
  const auto& corner = cloud->at(62, 47);  // (63, 47) is one of the holes
  REQUIRE(corner.z == Approx(2.0).margin(1e-3));
  REQUIRE(corner.x == Approx((62 - 31.5) * 2.0 / 58.0).margin(1e-3));
  REQUIRE(corner.y == Approx((47 - 23.5) * 2.0 / 58.0).margin(1e-3));
}

TEST_CASE("bad datasets fail with the file and the reason", "[dataset][bad-input]") {
  test::TempDir dir("dsbad");
  const std::string root = dir.str();

  SECTION("missing folder") {
    REQUIRE_THROWS_WITH(io::Dataset::open(root + "/nowhere"), Catch::Contains("nowhere") && Catch::Contains("does not exist"));
  }
  writeSmallDataset(root, 4);
  SECTION("a gap in the frame numbering") {
    fs::remove(root + "/depth/000001.png");
    REQUIRE_THROWS_WITH(io::Dataset::open(root), Catch::Contains("000001.png is missing"));
  }
  SECTION("a frame file that disappears after opening") {
    const auto ds = io::Dataset::open(root);
    fs::remove(root + "/depth/000003.png");
    REQUIRE_THROWS_WITH(ds.depth(3), Catch::Contains("000003.png") && Catch::Contains("missing"));
    REQUIRE_THROWS_WITH(ds.depth(7), Catch::Contains("frame 7") && Catch::Contains("4 frames"));
  }
  SECTION("a depth PNG of the wrong size") {
    io::writePng16(root + "/depth/000002.png", DepthImage(32, 24));
    const auto ds = io::Dataset::open(root);
    REQUIRE_THROWS_WITH(ds.frame<pcl::PointXYZ>(2), Catch::Contains("000002.png") && Catch::Contains("32x24"));
  }
  SECTION("a depth PNG of the wrong bit depth") {
    io::writePngGray8(root + "/depth/000002.png", LabelImage(64, 48));
    const auto ds = io::Dataset::open(root);
    REQUIRE_THROWS_WITH(ds.depth(2), Catch::Contains("000002.png") && Catch::Contains("16-bit"));
  }
  SECTION("an RGB image missing for one frame") {
    fs::remove(root + "/rgb/000003.png");
    REQUIRE_THROWS_WITH(io::Dataset::open(root), Catch::Contains("rgb/000003.png") && Catch::Contains("missing"));
  }
  SECTION("depth_scale <= 0") {
    test::writeText(root + "/camera.json",
                    R"({"width":64,"height":48,"fx":58,"fy":58,"cx":31.5,"cy":23.5,"depth_scale":-5000})");
    REQUIRE_THROWS_WITH(io::Dataset::open(root), Catch::Contains("camera.json") && Catch::Contains("depth_scale"));
  }
  SECTION("malformed camera.json") {
    test::writeText(root + "/camera.json", R"({"width":64,"height":48,"fx":58,)");
    REQUIRE_THROWS_WITH(io::Dataset::open(root), Catch::Contains("camera.json") && Catch::Contains("malformed JSON"));
    test::writeText(root + "/camera.json", R"({"width":64,"height":48,"fx":"58","fy":58,"cx":1,"cy":1,"depth_scale":1})");
    REQUIRE_THROWS_WITH(io::Dataset::open(root), Catch::Contains("\"fx\" must be a number"));
    test::writeText(root + "/camera.json", R"({"width":64,"height":48,"fy":58,"cx":1,"cy":1,"depth_scale":1})");
    REQUIRE_THROWS_WITH(io::Dataset::open(root), Catch::Contains("missing field \"fx\""));
    fs::remove(root + "/camera.json");
    REQUIRE_THROWS_WITH(io::Dataset::open(root), Catch::Contains("camera.json") && Catch::Contains("cannot open"));
  }
  SECTION("fewer odometry lines than frames") {
    test::writeText(root + "/odometry.txt", "0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1\n");
    REQUIRE_THROWS_WITH(io::Dataset::open(root), Catch::Contains("odometry.txt") && Catch::Contains("2 poses for 4 frames"));
  }
  SECTION("a non-unit quaternion in the odometry") {
    test::writeText(root + "/odometry.txt", "0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1\n0.2 0 0 0 1 1 0 1\n0.3 0 0 0 0 0 0 1\n");
    REQUIRE_THROWS_WITH(io::Dataset::open(root), Catch::Contains("odometry.txt:3") && Catch::Contains("norm"));
  }
  SECTION("a non-finite quaternion in the ground truth") {
    test::writeText(root + "/groundtruth.txt", "0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 inf\n0.2 0 0 0 0 0 0 1\n0.3 0 0 0 0 0 0 1\n");
    REQUIRE_THROWS_WITH(io::Dataset::open(root), Catch::Contains("groundtruth.txt:2"));
  }
  SECTION("a malformed scene.json") {
    test::writeText(root + "/scene.json", R"({"plane":[0,0,0]})");
    REQUIRE_THROWS_WITH(io::Dataset::open(root), Catch::Contains("scene.json") && Catch::Contains("[a,b,c,d]"));
  }
  SECTION("a label value outside the dataset codes") {
    io::writePngGray8(root + "/labels/000001.png", LabelImage(64, 48, 1, 9));
    const auto ds = io::Dataset::open(root);
    REQUIRE_THROWS_WITH(ds.labels(1), Catch::Contains("000001.png") && Catch::Contains("label value 9"));
  }
}

TEST_CASE("a dataset writer refuses a folder it cannot create", "[dataset][bad-input]") {
  test::TempDir dir("dsw");
  test::writeText(dir / "file", "x");
  REQUIRE_THROWS_WITH(io::DatasetWriter(dir / "file/sub", smallCamera()), Catch::Contains("cannot create"));
}

TEST_CASE("the real TUM RGB-D frame reads as metric Kinect depth", "[dataset][real]") {
  DEMOSEG_REQUIRE_SHARED("open3d-rgbd-tum-frame/TUM_depth.png");
  const auto depth = io::readPng16(test::sharedData("open3d-rgbd-tum-frame/TUM_depth.png"), {640, 480});
  const CameraIntrinsics tum{640, 480, 525.0, 525.0, 319.5, 239.5, 5000.0};
  const auto rgb = io::readPngRgb(test::sharedData("open3d-rgbd-tum-frame/TUM_color.png"), {640, 480});
  const auto cloud = io::backproject<pcl::PointXYZRGB>(depth, tum, &rgb);
  std::size_t valid = 0, nonzero = 0;
  double zmin = 1e9, zmax = 0;
  for (auto v : depth.data) nonzero += v != 0;
  for (const auto& p : *cloud) {
    if (!std::isfinite(p.z)) continue;
    ++valid;
    zmin = std::min<double>(zmin, p.z);
    zmax = std::max<double>(zmax, p.z);
  }
  INFO("valid " << valid << " depth " << zmin << " .. " << zmax << " m");
  REQUIRE(valid == nonzero);
  // A Kinect v1 indoors: readings between its 0.4 m near limit and the ~10 m where its 11-bit disparity
  // runs out, on most of the image
  // (TUM frames typically miss 5-30 % of pixels on edges, dark and specular surfaces).
  REQUIRE(zmin >= 0.4);
  REQUIRE(zmax <= 10.0);
  REQUIRE(valid > 0.6 * 640 * 480);
  REQUIRE(valid < 640 * 480);

  // The same frame through the TUM sequence reader (rgb.txt / depth.txt associated by timestamp).
  test::TempDir dir("tum");
  fs::create_directories(dir / "depth");
  fs::create_directories(dir / "rgb");
  fs::copy_file(test::sharedData("open3d-rgbd-tum-frame/TUM_depth.png"), dir / "depth/1.000000.png");
  fs::copy_file(test::sharedData("open3d-rgbd-tum-frame/TUM_color.png"), dir / "rgb/1.010000.png");
  test::writeText(dir / "depth.txt", "# depth maps\n1.000000 depth/1.000000.png\n");
  test::writeText(dir / "rgb.txt", "# color images\n1.010000 rgb/1.010000.png\n");
  test::writeText(dir / "groundtruth.txt", "# ground truth\n0.990 1 2 3 0 0 0 1\n1.004 1.1 2 3 0 0 0 1\n");
  const auto ds = io::Dataset::open(dir.str());
  REQUIRE(ds.format() == io::Dataset::Format::TumRgbd);
  REQUIRE(ds.size() == 1);
  REQUIRE(ds.hasRgb());
  REQUIRE_FALSE(ds.hasOdometry());
  REQUIRE(ds.truePose(0)->translation().x() == Approx(1.1));  // nearest stamp to 1.000
  const auto f = ds.frame<pcl::PointXYZRGB>(0);
  std::size_t valid2 = 0;
  for (const auto& p : *f.cloud) valid2 += std::isfinite(p.z);
  REQUIRE(valid2 == valid);
}
