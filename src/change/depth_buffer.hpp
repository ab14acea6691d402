#pragma once
// Internal: a scan seen as a depth image from its own sensor, so that "is this 3D point free, occupied or
// hidden in that frame?" costs one projection instead of a ray cast through an octree. An organized scan is
// its own depth image once its pinhole intrinsics are recovered (a least-squares fit of u = fx x/z + cx);
// an unorganized scan is z-buffered at about its own angular point density.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "demoseg/change/diff.hpp"

namespace demoseg::change::detail {

enum class Visibility : std::uint8_t {
  Unobserved,  ///< outside the view, or no reading along the ray
  Kept,        ///< the frame's surface is at the point's depth (within tolerance)
  SeenThrough, ///< the frame's surface is behind the point: the point's place is free space
  Hidden,      ///< the frame's surface is in front of the point: it cannot say
};

class DepthBuffer {
 public:
  explicit DepthBuffer(const Scan& scan);

  /// Pixel index of a sensor-frame point, or -1 if it projects outside the image or behind the sensor.
  int pixelOf(const Eigen::Vector3f& q) const {
    if (!(q.z() > 0.0f)) return -1;
    const float u = fx_ * q.x() / q.z() + cx_, v = fy_ * q.y() / q.z() + cy_;
    const int iu = static_cast<int>(u + 0.5f), iv = static_cast<int>(v + 0.5f);
    if (u < -0.5f || v < -0.5f || iu >= width_ || iv >= height_) return -1;
    return iv * width_ + iu;
  }
  float depth(int pixel) const { return depth_[static_cast<std::size_t>(pixel)]; }
  /// Index into the scan's points of the surface seen at `pixel` (-1: none).
  std::int32_t pointAt(int pixel) const { return index_[static_cast<std::size_t>(pixel)]; }
  bool organized() const { return organized_; }
  float fx() const { return fx_; }
  float fy() const { return fy_; }
  float cx() const { return cx_; }
  float cy() const { return cy_; }
  /// Sub-pixel column of a sensor-frame point with q.z() > 0.
  float column(const Eigen::Vector3f& q) const { return fx_ * q.x() / q.z() + cx_; }
  /// Smallest depth of any reading (0 if none): bounds how far a projector ray must be followed.
  float minDepth() const { return min_depth_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  bool fitPinhole(const Scan& scan);
  void zbuffer(const Scan& scan);

  int width_ = 0, height_ = 0;
  float fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0;
  bool organized_ = false;
  float min_depth_ = 0;
  std::vector<float> depth_;          // along the optical axis, 0 = none
  std::vector<std::int32_t> index_;
};

}  // namespace demoseg::change::detail
