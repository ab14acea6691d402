#pragma once
// A plain, row-major image buffer. Kept free of any image library so that every module (and the simulator)
// can pass depth, colour and label images around without pulling libpng or OpenCV into its headers.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace demoseg {

template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<T> data;  // row-major, interleaved channels

  Image() = default;
  Image(int w, int h, int c = 1, T fill = T{})
      : width(w), height(h), channels(c), data(static_cast<std::size_t>(w) * h * c, fill) {}

  bool empty() const { return data.empty(); }
  std::size_t index(int u, int v, int c = 0) const {
    return (static_cast<std::size_t>(v) * width + u) * channels + c;
  }
  T& at(int u, int v, int c = 0) { return data[index(u, v, c)]; }
  const T& at(int u, int v, int c = 0) const { return data[index(u, v, c)]; }
};

using DepthImage = Image<std::uint16_t>;  ///< raw sensor units; metres = value / depth_scale, 0 = no reading
using RgbImage = Image<std::uint8_t>;     ///< 3 channels, RGB order
using LabelImage = Image<std::uint8_t>;   ///< dataset label codes (see Label)

/// Ground-truth and output label codes of the dataset format (DESIGN.md, Contracts).
enum Label : std::uint8_t { kNoReading = 0, kWall = 1, kObstacle = 2, kOther = 3 };

}  // namespace demoseg
