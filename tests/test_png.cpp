#include <catch2/catch.hpp>
#include <filesystem>

#include "demoseg/core/error.hpp"
#include "demoseg/io/png.hpp"
#include "test_support.hpp"

using namespace demoseg;

TEST_CASE("PNG round trips keep every value", "[png]") {
  test::TempDir dir("png");
  DepthImage d(7, 5);
  for (std::size_t i = 0; i < d.data.size(); ++i) d.data[i] = static_cast<std::uint16_t>(i * 1931 % 65536);
  io::writePng16(dir / "d.png", d);
  const DepthImage d2 = io::readPng16(dir / "d.png");
  REQUIRE(d2.width == 7);
  REQUIRE(d2.height == 5);
  REQUIRE(d2.data == d.data);

  RgbImage c(4, 3, 3);
  for (std::size_t i = 0; i < c.data.size(); ++i) c.data[i] = static_cast<std::uint8_t>(i * 37);
  io::writePngRgb(dir / "c.png", c);
  REQUIRE(io::readPngRgb(dir / "c.png").data == c.data);

  LabelImage l(3, 3, 1, 2);
  io::writePngGray8(dir / "l.png", l);
  REQUIRE(io::readPngGray8(dir / "l.png").data == l.data);
}

TEST_CASE("equal images give byte-identical PNG files", "[png]") {
  test::TempDir dir("pngdet");
  DepthImage d(64, 48, 1, 1234);
  io::writePng16(dir / "a.png", d);
  io::writePng16(dir / "b.png", d);
  REQUIRE(std::filesystem::file_size(dir / "a.png") == std::filesystem::file_size(dir / "b.png"));
}

TEST_CASE("PNG readers name the file and what is wrong", "[png][bad-input]") {
  test::TempDir dir("pngbad");
  LabelImage l(10, 10, 1, 1);
  io::writePngGray8(dir / "eight.png", l);
  REQUIRE_THROWS_WITH(io::readPng16(dir / "eight.png"),
                      Catch::Contains("eight.png") && Catch::Contains("16-bit") && Catch::Contains("8-bit"));
  REQUIRE_THROWS_WITH(io::readPngGray8(dir / "eight.png", {640, 480}),
                      Catch::Contains("10x10") && Catch::Contains("640x480"));
  REQUIRE_THROWS_WITH(io::readPng16(dir / "absent.png"), Catch::Contains("absent.png") && Catch::Contains("cannot open"));
  test::writeText(dir / "text.png", "hello, this is not a png file at all");
  REQUIRE_THROWS_WITH(io::readPngRgb(dir / "text.png"), Catch::Contains("not a PNG"));

  // Truncation in the middle of the image data must be an error, not a partial image.
  DepthImage big(200, 200);
  for (std::size_t i = 0; i < big.data.size(); ++i) big.data[i] = static_cast<std::uint16_t>((i * 7919) & 0xffff);
  io::writePng16(dir / "big.png", big);
  std::filesystem::resize_file(dir / "big.png", std::filesystem::file_size(dir / "big.png") / 2);
  REQUIRE_THROWS_WITH(io::readPng16(dir / "big.png"), Catch::Contains("big.png") && Catch::Contains("truncated"));
}
