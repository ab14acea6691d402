// libFuzzer target: PCD files through demoseg::io::loadCloud (docs/fuzzing.md).
#include "fuzz_cloud.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return demoseg::fuzz::fuzzCloud("in.pcd", data, size);
}
