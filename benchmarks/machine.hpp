#pragma once
// What every benchmark prints first: the machine its figures were measured on.
#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

namespace demoseg::bench {

inline std::string cpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

// The upper median (0 for none): what the benchmarks report beside their reference runs.
inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace demoseg::bench
