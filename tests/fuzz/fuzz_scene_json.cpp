// libFuzzer target: a dataset's scene.json (read by the tool's segment, bench, diff and progress) through
// parseSceneJson.
#include <cmath>

#include "demoseg/core/error.hpp"
#include "demoseg/io/dataset.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto s = demoseg::io::parseSceneJson(text, "scene.json");
    if (s.plane && !(std::abs(s.plane->normal().norm() - 1) < 1e-9)) std::abort();
    for (const auto& c : s.cylinders) {
      if (!c.point.allFinite() || !(std::abs(c.direction.norm() - 1) < 1e-9) || !(c.radius > 0) || !(c.length > 0))
        std::abort();
    }
  } catch (const demoseg::Error&) {
  }
  return 0;
}
