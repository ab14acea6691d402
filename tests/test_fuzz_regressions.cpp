// Regression tests for what the libFuzzer targets of tests/fuzz found (docs/fuzzing.md): each input is the
// smallest form of a crashing, leaking or undefined-behaviour input, and each must now be a clear IoError
// naming the file (or, where the file is legal, load without undefined behaviour).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <pcl/point_types.h>

#include "demoseg/change/sequence.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/io/cloud_io.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/io/png.hpp"
#include "test_support.hpp"

using namespace demoseg;
using Catch::Contains;

namespace {
const char* const kXyzHeader = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
}

TEST_CASE("fuzz pcd: a header without FIELDS is rejected before PCL reads it", "[fuzz-regression][cloud_io]") {
  // PCL 1.13's PCDReader::read dereferences a null pointer on this file (SEGV; fuzz_pcd, 23 of 42 crashes).
  test::TempDir dir("fuzzpcd");
  test::writeText(dir / "nofields.pcd", "DATA ascii\n");
  REQUIRE_THROWS_AS(io::loadCloud<pcl::PointXYZ>(dir / "nofields.pcd"), IoError);
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "nofields.pcd"),
                      Contains("nofields.pcd") && Contains("no FIELDS line"));
  // The same with the other header lines present but FIELDS misspelt (the fuzzer's form of it).
  test::writeText(dir / "misspelt.pcd", std::string("VERSION 0.7\nF7N.IELDS x y z\nSIZE 4 4 4\nTYPE F F F\n") +
                                            "WIDTH 1\nHEIGHT 1\nDATA ascii\n1 2 3\n");
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "misspelt.pcd"),
                      Contains("misspelt.pcd:2") && Contains("line starts with 'F7N.IELDS'"));
}

TEST_CASE("fuzz pcd: a header line PCL does not recognise is rejected, whatever splits it", "[fuzz-regression][cloud_io]") {
  // A line "," (or one of white space) before FIELDS ends PCL 1.13's header and it SEGVs as without FIELDS;
  // demoseg's first check split on commas too and skipped the line as empty (fuzz_pcd, second run).
  test::TempDir dir("fuzzpcd");
  const std::string rest = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n";
  test::writeText(dir / "comma.pcd", ",\n" + rest);
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "comma.pcd"),
                      Contains("comma.pcd:1") && Contains("this line starts with ','"));
  test::writeText(dir / "blank.pcd", " \t\n" + rest);
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "blank.pcd"),
                      Contains("blank.pcd:1: blank PCD header line holding only white space"));
  // Comments and empty lines are fine, as for PCL.
  test::writeText(dir / "ok.pcd", "# a comment\n\n  # indented comment\n" + rest);
  REQUIRE(io::loadCloud<pcl::PointXYZ>(dir / "ok.pcd")->size() == 1);
}

TEST_CASE("fuzz pcd: binary data that begins like a header line is rejected", "[fuzz-regression][cloud_io]") {
  // PCL 1.13 keeps parsing header keywords after DATA: 12 bytes of binary data starting "COLUMNS" made it
  // re-declare the fields and crash (SEGV / use-after-free under ASan, std::length_error without; fuzz_pcd).
  test::TempDir dir("fuzzpcd");
  test::writeText(dir / "cols.pcd", std::string(kXyzHeader) + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\nCOLUMNS9\x01\x02\x03\n");
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "cols.pcd"),
                      Contains("cols.pcd:9: the data after the DATA line starts with 'COLUMNS'"));
}

TEST_CASE("fuzz pcd: a count too large for an integer is an error, not undefined behaviour", "[fuzz-regression][cloud_io]") {
  // toCount() cast 1e300 to std::uint64_t (UBSan: "outside the range of representable values").
  test::TempDir dir("fuzzpcd");
  for (const char* v : {"1e300", "nan", "-0.5", "4294967296", "inf"}) {
    test::writeText(dir / "big.pcd", std::string(kXyzHeader) + "WIDTH " + v + "\nHEIGHT 1\nDATA ascii\n1 2 3\n");
    REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "big.pcd"), Contains("big.pcd:5") && Contains(v));
  }
}

TEST_CASE("fuzz pcd/ply: a file of zero points loads as an empty cloud", "[fuzz-regression][cloud_io]") {
  // pcl::fromPCLPointCloud2 took &cloud[0] of the empty cloud (UBSan: reference binding to null pointer).
  test::TempDir dir("fuzzempty");
  test::writeText(dir / "empty.pcd", std::string(kXyzHeader) + "WIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n");
  test::writeText(dir / "empty.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n"
                                     "property float y\nproperty float z\nend_header\n");
  for (const char* name : {"empty.pcd", "empty.ply"}) {
    INFO(name);
    REQUIRE(io::loadCloud<pcl::PointXYZ>(dir / name)->empty());
    REQUIRE(io::loadCloud<pcl::PointXYZRGB>(dir / name)->empty());
  }
}

TEST_CASE("fuzz pcd: an ascii row with the wrong number of values is an error", "[fuzz-regression][cloud_io]") {
  // PCL warns ("Possibly malformed PCD file") and returns success with the missing values as 0.
  test::TempDir dir("fuzzrow");
  test::writeText(dir / "short_row.pcd", std::string(kXyzHeader) + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4\n");
  REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZ>(dir / "short_row.pcd"),
                      Contains("short_row.pcd") && Contains("point 1 has 1 values, the header declares 3"));
}

TEST_CASE("fuzz pcd: field declarations PCL would trust are checked", "[fuzz-regression][cloud_io]") {
  test::TempDir dir("fuzzfields");
  auto load = [&](const std::string& text) {
    test::writeText(dir / "f.pcd", text);
    return io::loadCloud<pcl::PointXYZ>(dir / "f.pcd");
  };
  REQUIRE_THROWS_WITH(load("FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nDATA ascii\n1 2 3\n"),
                      Contains("SIZE '3' is not 1, 2, 4 or 8"));
  REQUIRE_THROWS_WITH(load("FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nWIDTH 1\nHEIGHT 1\nDATA ascii\n1 2 3\n"),
                      Contains("TYPE 'Q' is not I, U or F"));
  REQUIRE_THROWS_WITH(load("FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nDATA ascii\n1 2 3\n"),
                      Contains("3 FIELDS but 2 SIZE"));
  REQUIRE_THROWS_WITH(load("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 0 1\nWIDTH 1\nHEIGHT 1\nDATA ascii\n1 3\n"),
                      Contains("COUNT must be at least 1"));
  REQUIRE_THROWS_WITH(load("FIELDS x y z\nSIZE 4 4 4\nTYPE I I I\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n"),
                      Contains("'x' field is not one 32-bit float"));
  // binary_compressed whose size words claim more than LZF can expand to (PCL would allocate it first).
  std::string bc = std::string(kXyzHeader) + "WIDTH 100000000\nHEIGHT 1\nPOINTS 100000000\nDATA binary_compressed\n";
  const std::uint32_t sizes[2] = {16, 1200000000u};
  bc.append(reinterpret_cast<const char*>(sizes), sizeof sizes).append(16, '\0');
  REQUIRE_THROWS_WITH(load(bc), Contains("16 compressed bytes cannot hold 1200000000"));
}

TEST_CASE("fuzz ply: header lines PCL's PLY parser half understands are rejected before it runs", "[fuzz-regression][cloud_io]") {
  // PCL 1.13 (Debian's build keeps its asserts) abort()s in PLYReader::vertexScalarPropertyCallback ("Assertion
  // `false' failed", ply_io.cpp:298) or vertexColorCallback on a vertex element with a mangled or stray line
  // among its properties (fuzz_ply, 11 crashes); abort() cannot be caught, so the header is checked first.
  test::TempDir dir("fuzzply");
  const std::string head = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n";
  const std::string data(12, '\0');
  auto load = [&](const std::string& text) {
    test::writeText(dir / "f.ply", text);
    return io::loadCloud<pcl::PointXYZRGB>(dir / "f.ply");
  };
  REQUIRE_THROWS_WITH(load(head + "char green\nproperty float y\nproperty float z\nend_header\n" + data),
                      Contains("f.ply:5: unknown PLY header line 'char'"));
  REQUIRE_THROWS_WITH(load(head + "properti float y\nproperty float z\nend_header\n" + data),
                      Contains("f.ply:5: unknown PLY header line 'properti'"));
  REQUIRE_THROWS_WITH(load(head + "property float y\nproperty float z\nproperty float red\nend_header\n" + data + "1234"),
                      Contains("vertex colour 'red' is float, expected uchar"));
  REQUIRE_THROWS_WITH(load(head + "property float y\nproperty float z\nproperty uchar red" + std::string(4, '\0') +
                           "\nend_header\n" + data + "1"),
                      Contains("f.ply:7: PLY header token holds a byte (0)"));
  REQUIRE_THROWS_WITH(load(head + "property float y\nproperty float y\nend_header\n" + data),
                      Contains("a second PLY property 'y'"));
  REQUIRE_THROWS_WITH(load(head + "property double y\nproperty float z\nend_header\n" + data + "1234"),
                      Contains("PLY vertex 'y' is double"));
  // The layout PCL writes (vertex, then an empty face list and its camera element) still loads.
  pcl::PointCloud<pcl::PointXYZRGB> c;
  c.push_back(pcl::PointXYZRGB(1.0f, 2.0f, 3.0f));
  c.back().x = 0.5f;
  io::saveCloud(dir / "ok.ply", c);
  REQUIRE(io::loadCloud<pcl::PointXYZRGB>(dir / "ok.ply")->points.at(0).x == 0.5f);
}

TEST_CASE("fuzz ply: colour properties PCL cannot pack into its rgb field are rejected", "[fuzz-regression][cloud_io]") {
  // PCL packs uchar colours into one 4-byte rgb field that "red" reserves and "blue" writes: a "blue" with
  // no "red" before it writes 4 bytes past the last vertex and abort()s in vertexScalarPropertyCallback
  // (the two files in tests/fuzz/findings/, found by the fixed seed-1 run of fuzz_ply).
  for (const char* name : {"ply-pcl-assert-colour-without-red.ply", "ply-pcl-assert-vertexScalarPropertyCallback.ply"}) {
    const std::string path = std::string(DEMOSEG_SOURCE_DIR) + "/tests/fuzz/findings/" + name;
    REQUIRE_THROWS_WITH(io::loadCloud<pcl::PointXYZRGB>(path),
                        Contains(name) && Contains("colours must be the consecutive uchar properties red, green, blue"));
  }
  test::TempDir dir("fuzzplyrgb");
  const std::string head = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                           "property float z\n";
  auto load = [&](const std::string& props, std::size_t colour_bytes) {
    test::writeText(dir / "c.ply", head + props + "end_header\n" + std::string(12 + colour_bytes, '\0'));
    return io::loadCloud<pcl::PointXYZRGB>(dir / "c.ply");
  };
  const std::string red = "property uchar red\n", green = "property uchar green\n", blue = "property uchar blue\n";
  const std::string alpha = "property uchar alpha\n", other = "property uchar flag\n";
  REQUIRE_THROWS_WITH(load(green + blue, 2), Contains("consecutive uchar properties red, green, blue"));
  REQUIRE_THROWS_WITH(load(red + green, 2), Contains("consecutive uchar properties red, green, blue"));
  REQUIRE_THROWS_WITH(load(blue + green + red, 3), Contains("consecutive uchar properties red, green, blue"));
  REQUIRE_THROWS_WITH(load(red + other + green + blue, 4), Contains("consecutive uchar properties red, green, blue"));
  REQUIRE_THROWS_WITH(load("property uchar diffuse_green\nproperty uchar diffuse_blue\n", 2),
                      Contains("consecutive uchar properties diffuse_red, diffuse_green, diffuse_blue"));
  REQUIRE_THROWS_WITH(load(alpha, 1), Contains("'alpha' needs the red, green, blue properties before it"));
  REQUIRE_THROWS_WITH(load(alpha + red + green + blue, 4), Contains("'alpha' needs the red, green, blue"));
  // What PCL itself writes, and an unrelated uchar after the colours, still load with the colour intact.
  const std::string bytes = std::string(12, '\0') + "\x0a\x14\x1e\x07";
  test::writeText(dir / "rgbf.ply", head + red + green + blue + other + "end_header\n" + bytes);
  const auto cloud = io::loadCloud<pcl::PointXYZRGB>(dir / "rgbf.ply");
  REQUIRE(cloud->size() == 1);
  CHECK((int(cloud->points[0].r) == 10 && int(cloud->points[0].g) == 20 && int(cloud->points[0].b) == 30));
  test::writeText(dir / "rgba.ply", head + red + green + blue + alpha + "end_header\n" + bytes);
  CHECK(int(io::loadCloud<pcl::PointXYZRGB>(dir / "rgba.ply")->points.at(0).g) == 20);
}

TEST_CASE("fuzz png: a header declaring a huge image is rejected before any allocation", "[fuzz-regression][png]") {
  // 69 bytes, valid CRCs, IHDR 1000000 x 1000000 16-bit gray: the reader sized its row buffer from it
  // (2 TB: std::bad_alloc, or ASan's allocation-size-too-big).
  static const unsigned char kHuge[] = {
      0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00, 0x0f,
      0x42, 0x40, 0x00, 0x0f, 0x42, 0x40, 0x10, 0x00, 0x00, 0x00, 0x00, 0x29, 0x96, 0xbb, 0xe2, 0x00, 0x00, 0x00,
      0x0c, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0x60, 0xa0, 0x0c, 0x00, 0x00, 0x00, 0x40, 0x00, 0x01, 0xb7,
      0x34, 0x7c, 0xef, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
  test::TempDir dir("fuzzpng");
  test::writeText(dir / "huge.png", std::string(reinterpret_cast<const char*>(kHuge), sizeof kHuge));
  REQUIRE_THROWS_WITH(io::readPng16(dir / "huge.png"),
                      Contains("huge.png") && Contains("1000000x1000000, more than the 67108864 pixels"));
  REQUIRE_THROWS_AS(io::readPngRgb(dir / "huge.png"), IoError);
  // With an expected size the mismatch is reported from the header alone.
  REQUIRE_THROWS_WITH(io::readPng16(dir / "huge.png", {640, 480}), Contains("1000000x1000000, expected 640x480"));
}

TEST_CASE("fuzz png: a chunk longer than the file is rejected before libpng allocates it", "[fuzz-regression][png]") {
  // 69 bytes: IHDR 16x167 16-bit gray, then an sCAL chunk declaring 0x731cbe1e bytes. libpng allocated the
  // declared 1.9 GB (fuzz_png: out-of-memory) before finding the file short.
  static const unsigned char kBigChunk[] = {
      0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00, 0x00,
      0x00, 0x10, 0x00, 0x00, 0x00, 0xa7, 0x10, 0x00, 0x00, 0x00, 0x00, 0x1e, 0x70, 0x48, 0x59, 0x73, 0x1c, 0xbe,
      0x1e, 0x73, 0x43, 0x41, 0x4c, 0x00, 0x00, 0x00, 0x8d, 0x49, 0x44, 0xcc, 0x17, 0xa1, 0x43, 0x3a, 0x57, 0x56,
      0xcc, 0x41, 0x5e, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xe9, 0x42, 0x60, 0x82};
  test::TempDir dir("fuzzpng");
  test::writeText(dir / "bigchunk.png", std::string(reinterpret_cast<const char*>(kBigChunk), sizeof kBigChunk));
  for (int reader = 0; reader < 3; ++reader) {
    INFO("reader " << reader);
    auto read = [&] {
      if (reader == 0) io::readPng16(dir / "bigchunk.png");
      else if (reader == 1) io::readPngGray8(dir / "bigchunk.png");
      else io::readPngRgb(dir / "bigchunk.png");
    };
    REQUIRE_THROWS_WITH(read(), Contains("bigchunk.png: corrupt or truncated PNG: chunk 'sCAL' at byte 33 declares "
                                         "1931263518 bytes"));
  }
}

TEST_CASE("fuzz scene_json: a non-string obstacle type is an IoError", "[fuzz-regression][dataset]") {
  // nlohmann::json::value() threw json::type_error, which is no demoseg::Error: the tool reported an
  // internal error instead of naming the file.
  REQUIRE_THROWS_AS(io::parseSceneJson(R"({"obstacles":[{"type":5}]})", "scene.json"), IoError);
  REQUIRE_THROWS_WITH(io::parseSceneJson(R"({"obstacles":[{"type":[]}]})", "scene.json"),
                      Contains("scene.json: obstacles[0]: \"type\" must be a string"));
}

TEST_CASE("fuzz camera_json: a camera with more pixels than any reader allocates is an error", "[fuzz-regression][dataset]") {
  test::TempDir dir("fuzzcam");
  test::writeText(dir / "camera.json",
                  R"({"width":100000,"height":100000,"fx":1,"fy":1,"cx":0,"cy":0,"depth_scale":1000})");
  REQUIRE_THROWS_WITH(io::readCameraJson(dir / "camera.json"),
                      Contains("camera.json") && Contains("100000x100000 has more pixels"));
}

TEST_CASE("fuzz camera_json: a number beyond double's range is an IoError", "[fuzz-regression][dataset]") {
  // nlohmann's parser throws json::out_of_range (406, "number overflow"), which parseJson did not catch:
  // std::terminate in the fuzzer, an internal error in the tool (fuzz_camera_json, 16 crashes).
  test::TempDir dir("fuzzcam");
  test::writeText(dir / "camera.json", R"({"w]itdh":7771e30877738888c7ti)");
  REQUIRE_THROWS_WITH(io::readCameraJson(dir / "camera.json"),
                      Contains("camera.json: malformed JSON") && Contains("number overflow"));
  REQUIRE_THROWS_AS(io::parseSceneJson(R"({"plane":[1e400,0,0,1]})", "scene.json"), IoError);
}

TEST_CASE("fuzz scene_json: directions and planes near double's range normalise to unit length", "[fuzz-regression][dataset]") {
  // A plain norm() squares the components: [1e308,0,0] overflowed to an infinite length, normalize() returned
  // zeros, and the fuzzer's unit-length check aborted (fuzz_scene_json in CI, input "1e308"). Such a file is
  // legal JSON with a well-defined direction, so it must load with a unit direction, not be rejected.
  const auto s = io::parseSceneJson(
      R"({"plane":[1e308,1e308,0,1],"obstacles":[{"type":"cylinder","point":[0,0,1],"direction":[0,1e308,1e308],)"
      R"("radius":0.02,"length":0.5}]})",
      "scene.json");
  REQUIRE(s.plane);
  CHECK(s.plane->normal().norm() == Approx(1.0).margin(1e-12));
  CHECK(s.plane->normal().x() == Approx(std::sqrt(0.5)).margin(1e-12));
  REQUIRE(s.cylinders.size() == 1);
  CHECK(s.cylinders[0].direction.norm() == Approx(1.0).margin(1e-12));
  CHECK(s.cylinders[0].direction.z() == Approx(std::sqrt(0.5)).margin(1e-12));
  // Tiny components underflowed to a zero length and were rejected as "zero"; they are a direction too.
  const auto t = io::parseSceneJson(R"({"plane":[0,0,1e-200,1e-201]})", "scene.json");
  CHECK(t.plane->normal().z() == Approx(1.0).margin(1e-12));
  CHECK(t.plane->d() == Approx(0.1).margin(1e-12));
  // |d|/|n| beyond double's range has no finite form: an error naming the file, not an infinite offset.
  REQUIRE_THROWS_WITH(io::parseSceneJson(R"({"plane":[1e-300,0,0,1e300]})", "scene.json"),
                      Contains("scene.json: \"plane\"") && Contains("overflows"));
  REQUIRE_THROWS_WITH(io::parseSceneJson(R"({"obstacles":[{"type":"cylinder","point":[0,0,1],"direction":[0,0,0],)"
                                         R"("radius":0.02,"length":0.5}]})",
                                         "scene.json"),
                      Contains("obstacles[0]: \"direction\" is zero"));
}

TEST_CASE("segment JSON (--poses): a frame index that is not a frame number is an IoError", "[fuzz-regression][change]") {
  // Found reviewing the tool's JSON inputs beside the fuzz targets: {"index": -1} became 2^64-1 through
  // get<size_t>, resize(k + 1) wrapped to 0, and the pose was written out of bounds (heap overflow); a huge
  // index allocated that many poses.
  test::TempDir dir("segjson");
  const std::string pose = R"("pose":[0,0,0,0,0,0,1])";
  for (const char* index : {"-1", "18446744073709551615", "1e12", "2.5", "\"3\""}) {
    INFO(index);
    test::writeText(dir / "seg.json", std::string(R"({"frames":[{"index":)") + index + "," + pose + "}]}");
    REQUIRE_THROWS_WITH(change::readSegmentPoses(dir / "seg.json"),
                        Contains("seg.json: frames[0].index") && Contains("is not a frame index"));
  }
  test::writeText(dir / "seg.json", std::string(R"({"frames":[{"index":2,)") + pose + "}]}");
  REQUIRE(change::readSegmentPoses(dir / "seg.json").T_0_k.size() == 3);
}
