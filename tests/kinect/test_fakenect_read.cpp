// The fakenect recording reader (fakenect.hpp, checkFakenectRecording): what fakenect itself would crash,
// exit() or stall on is an IoError naming the file; fuzz_fakenect (tests/fuzz) drives the same reader.
#include <catch2/catch.hpp>
#include <string>

#include "demoseg/core/error.hpp"
#include "demoseg/kinect/fakenect.hpp"
#include "test_support.hpp"

using namespace demoseg;
using Catch::Contains;

namespace {
const std::string kPgm = "P5 640 480 65535\n", kPpm = "P6 640 480 255\n";
std::string depthFrame(unsigned char lo = 0x00, unsigned char hi = 0x04) {
  std::string s = kPgm;
  for (int i = 0; i < 640 * 480; ++i) s += std::string{static_cast<char>(lo), static_cast<char>(hi)};
  return s;
}
void writeRecording(const test::TempDir& dir, const std::string& index) {
  test::writeText(dir / "INDEX.txt", index);
  test::writeText(dir / "a-1000.000000-0.dump", std::string(12, '\0'));
  test::writeText(dir / "d-1000.500000-2000000.pgm", depthFrame());
  test::writeText(dir / "r-1000.500000-2000000.ppm", kPpm + std::string(640 * 480 * 3, '\x40'));
}
const std::string kGood = "a-1000.000000-0.dump\nd-1000.500000-2000000.pgm\nr-1000.500000-2000000.ppm\n";
}  // namespace

TEST_CASE("fakenect reader: the exporter's layout passes and reads back", "[fakenect-format][fuzz-regression]") {
  test::TempDir dir("fnread");
  writeRecording(dir, kGood);
  const auto e = kinect::checkFakenectRecording(dir.str());
  REQUIRE(e.size() == 3);
  REQUIRE(e[1].type == 'd');
  REQUIRE(e[1].seconds == Approx(1000.5));
  REQUIRE(e[1].ticks == 2000000u);
  REQUIRE(kinect::readFakenectDepth(e[1].file).at(7) == 1024);
  REQUIRE(kinect::readFakenectRgb(e[2].file).at(5) == 0x40);
}

TEST_CASE("fakenect reader: what fakenect would misread is an error naming the file", "[fakenect-format][fuzz-regression]") {
  test::TempDir dir("fnbad");
  auto check = [&](const std::string& index) {
    writeRecording(dir, index);
    return kinect::checkFakenectRecording(dir.str());
  };
  REQUIRE_THROWS_WITH(check(kGood + "\n"), Contains("INDEX.txt:4: empty line"));
  REQUIRE_THROWS_WITH(check("../d-1.0-1.pgm\n"), Contains("INDEX.txt:1") && Contains("not a plain file name"));
  REQUIRE_THROWS_WITH(check("x-1.0-1.pgm\n"), Contains("is not a fakenect file name"));
  REQUIRE_THROWS_WITH(check("d-1.0-1.ppm\n"), Contains("should end in .pgm"));
  REQUIRE_THROWS_WITH(check("d-1e9-1.pgm\n"), Contains("recording time '1e9' is not a non-negative decimal"));
  REQUIRE_THROWS_WITH(check("d-1.0-99999999999.pgm\n"), Contains("is not a 32-bit unsigned number"));
  REQUIRE_THROWS_WITH(check("a-1000.000000-0.dump\nd-999.000000-1.pgm\n"), Contains("INDEX.txt:2: recording time 999"));
  REQUIRE_THROWS_WITH(check("a-1000.000000-0.dump\nd-5000.000000-1.pgm\n"),
                      Contains("INDEX.txt:2: recording time jumps by 4000"));
  REQUIRE_THROWS_WITH(check("a-1000.000000-0.dump\n"), Contains("lists no depth frame"));
  REQUIRE_THROWS_WITH(check("d-1001.000000-1.pgm\n"), Contains("d-1001.000000-1.pgm: missing"));
  writeRecording(dir, kGood);
  test::writeText(dir / "d-1000.500000-2000000.pgm", kPgm + "\x01\x02");
  REQUIRE_THROWS_WITH(kinect::checkFakenectRecording(dir.str()),
                      Contains("d-1000.500000-2000000.pgm: truncated frame: 2 bytes after the header"));
  test::writeText(dir / "d-1000.500000-2000000.pgm", "P5\n640 480\n65535\n" + depthFrame().substr(kPgm.size()));
  REQUIRE_THROWS_WITH(kinect::checkFakenectRecording(dir.str()), Contains("header is not \"P5 640 480 65535\" on one line"));
  test::writeText(dir / "d-1000.500000-2000000.pgm", depthFrame(0x00, 0x10));  // 4096: byte-swapped 16
  REQUIRE_THROWS_WITH(kinect::checkFakenectRecording(dir.str()), Contains("holds 4096, not an 11-bit raw depth"));
  test::writeText(dir / "a-1000.000000-0.dump", std::string(11, '\0'));
  test::writeText(dir / "d-1000.500000-2000000.pgm", depthFrame());
  REQUIRE_THROWS_WITH(kinect::checkFakenectRecording(dir.str()), Contains("an accelerometer dump must be 12 bytes"));
}
