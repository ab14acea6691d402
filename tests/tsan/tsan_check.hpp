// The TSan test programs' check. They are plain executables (this clang tree builds no Catch2 main): count
// every failure, print the first 20 of a scenario, from any thread.
#pragma once

#include <chrono>
#include <cstdio>
#include <mutex>

namespace tsan_check {
using Clock = std::chrono::steady_clock;
inline std::mutex g_out;
inline int g_failures = 0;
inline const char* g_scenario = "";
inline double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
}  // namespace tsan_check

#define CHECK(cond, ...)                                                                           \
  do {                                                                                             \
    if (!(cond)) {                                                                                 \
      std::lock_guard<std::mutex> lock_(tsan_check::g_out);                                        \
      if (++tsan_check::g_failures <= 20) {                                                        \
        std::printf("%s: FAILED %s (line %d): ", tsan_check::g_scenario, #cond, __LINE__);         \
        std::printf(__VA_ARGS__);                                                                  \
        std::printf("\n");                                                                         \
      }                                                                                            \
    }                                                                                              \
  } while (0)
