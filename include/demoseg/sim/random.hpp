#pragma once
// The simulator's only source of randomness. std::mt19937_64's output sequence is fixed by the C++ standard,
// but std::normal_distribution and std::uniform_*_distribution are implementation-defined (libstdc++ and
// libc++ differ, and libstdc++ has changed between versions), so every distribution here is derived from the
// engine's raw 64-bit words by code we own. That keeps a seed's dataset byte-identical across toolchains.
#include <cmath>
#include <cstdint>
#include <random>

namespace demoseg::sim {

/// splitmix64 (Steele, Lea & Flood 2014): a bijective 64-bit mixer used to derive independent stream seeds.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  /// An independent generator for one purpose of one run (e.g. stream "noise of frame k"). Streams keep one
  /// frame's draws from shifting every later frame's, so changing, say, the dropout model of frame 3 does not
  /// change frame 4.
  static Rng stream(std::uint64_t seed, std::uint64_t purpose, std::uint64_t index = 0) {
    return Rng(splitmix64(splitmix64(splitmix64(seed) ^ purpose) ^ index));
  }

  std::uint64_t bits() { return engine_(); }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  bool bernoulli(double p) { return uniform() < p; }
  /// Uniform integer in [lo, hi] (inclusive), by rejection so that it is exactly unbiased.
  long long uniformInt(long long lo, long long hi) {
    const std::uint64_t span = static_cast<std::uint64_t>(hi - lo) + 1;
    if (span == 0) return static_cast<long long>(engine_());  // the full 64-bit range
    const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % span);
    std::uint64_t x;
    do x = engine_(); while (x >= limit);
    return lo + static_cast<long long>(x % span);
  }
  /// Standard normal by the Box–Muller transform (both outputs used).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]: log() stays finite
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * 3.14159265358979323846 * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }
  double normal(double mean, double stddev) { return mean + stddev * normal(); }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace demoseg::sim
