// libFuzzer target: a dataset's camera.json (also the tool's --camera file) through readCameraJson.
#include <cmath>

#include "demoseg/core/error.hpp"
#include "demoseg/io/dataset.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = demoseg::fuzz::inputFile("camera.json", data, size);
  try {
    const demoseg::CameraIntrinsics c = demoseg::io::readCameraJson(path);
    // What the reader promises: a camera that passes its own validation.
    if (c.width <= 0 || c.height <= 0 || !(c.fx > 0) || !(c.fy > 0) || !std::isfinite(c.cx) ||
        !std::isfinite(c.cy) || !(c.depth_scale > 0) || !std::isfinite(c.depth_scale))
      std::abort();
  } catch (const demoseg::Error&) {
  }
  return 0;
}
