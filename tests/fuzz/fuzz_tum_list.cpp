// libFuzzer target: a TUM RGB-D sequence's depth.txt / rgb.txt lists through Dataset::open (the images are
// not read; their names only have to be carried through).
#include "demoseg/core/error.hpp"
#include "demoseg/io/dataset.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fz = demoseg::fuzz;
  static const auto dir = fz::scratch() / "tum";
  std::filesystem::create_directories(dir);
  // The first half is depth.txt, the second rgb.txt (one input exercises both and their association).
  const std::size_t half = size / 2;
  fz::writeBytes(dir / "depth.txt", data, half);
  fz::writeBytes(dir / "rgb.txt", data + half, size - half);
  try {
    const auto ds = demoseg::io::Dataset::open(dir.string());
    if (ds.format() != demoseg::io::Dataset::Format::TumRgbd || ds.size() == 0) std::abort();
    for (std::size_t k = 0; k < ds.size(); ++k) {
      (void)ds.timestamp(k);
      (void)ds.depthPath(k);
    }
  } catch (const demoseg::Error&) {
  }
  return 0;
}
