#pragma once
// PNG reading and writing through libpng (kept out of this header). Every reader checks bit depth, channel
// count and, when asked, the size, and throws IoError naming the file and what was found instead.
#include <string>

#include "demoseg/core/image.hpp"

namespace demoseg::io {

/// What a PNG file must look like; width/height 0 = any size.
struct PngExpect {
  int width = 0;
  int height = 0;
};

/// 16-bit single-channel PNG (depth). 8-bit or colour files are rejected.
DepthImage readPng16(const std::string& path, PngExpect expect = {});
/// 8-bit single-channel PNG (labels, masks).
Image<std::uint8_t> readPngGray8(const std::string& path, PngExpect expect = {});
/// 8-bit RGB (or RGBA / palette / gray, converted) PNG.
RgbImage readPngRgb(const std::string& path, PngExpect expect = {});

/// Writers are byte-deterministic for equal input (fixed compression settings, no timestamps).
void writePng16(const std::string& path, const DepthImage& img);
void writePngGray8(const std::string& path, const Image<std::uint8_t>& img);
void writePngRgb(const std::string& path, const RgbImage& img);

}  // namespace demoseg::io
