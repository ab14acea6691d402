// libFuzzer target: one file through all three PNG readers (depth 16-bit, labels 8-bit gray, RGB).
#include "demoseg/core/error.hpp"
#include "demoseg/io/png.hpp"
#include "fuzz_support.hpp"

namespace {
template <typename Img>
void check(const Img& img, std::size_t channels) {
  if (img.width <= 0 || img.height <= 0 || static_cast<std::size_t>(img.channels) != channels ||
      img.data.size() != static_cast<std::size_t>(img.width) * img.height * channels)
    std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = demoseg::fuzz::inputFile("in.png", data, size);
  try {
    check(demoseg::io::readPng16(path), 1);
  } catch (const demoseg::Error&) {
  }
  try {
    check(demoseg::io::readPngGray8(path), 1);
  } catch (const demoseg::Error&) {
  }
  try {
    check(demoseg::io::readPngRgb(path), 3);
  } catch (const demoseg::Error&) {
  }
  return 0;
}
