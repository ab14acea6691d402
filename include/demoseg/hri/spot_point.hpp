#pragma once
// The 3D point of a laser spot from the registered depth image (docs/hri.md). One Kinect reading at 1.5 m
// has sigma_z = 3.2 mm and a disparity step of 6.5 mm, so the point is not read from the spot's pixel: a
// plane is fitted to the readings of the surface around it (a window of `window_radius_m` on the surface,
// only readings near the central depth, so a tube edge does not mix two surfaces) and the spot's pixel ray
// is intersected with that plane. Where the surface has no readings, or the point is outside the sensor's
// range, the result says so (never a guessed point).
#include <Eigen/Core>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"

namespace demoseg::hri {

struct SpotPointParams {
  double window_radius_m = 0.012;  ///< surface patch around the spot used for the local plane
  int min_window_px = 2, max_window_px = 12;  ///< its radius in pixels is clamped to this
  double min_valid_fraction = 0.35;  ///< of the window's pixels must have a reading on the spot's surface
  double min_range_m = 0.5, max_range_m = 4.0;  ///< Kinect v1 range: points outside are rejected
  /// Readings farther than this from the central depth belong to another surface (metres, plus 4 sigma_z).
  double surface_band_m = 0.015;
  void validate() const;
};

enum class SpotPointStatus { Ok, NoDepth, OutOfRange };
const char* toString(SpotPointStatus s);

struct SpotPoint {
  SpotPointStatus status = SpotPointStatus::NoDepth;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   ///< camera frame, metres (valid when Ok)
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< the local surface's normal, toward the camera
  int readings = 0;                                  ///< readings the plane was fitted to
  double rms_m = 0;                                  ///< their distance to the plane
};

SpotPoint spotPoint(const Eigen::Vector2d& pixel, const DepthImage& depth, const CameraIntrinsics& camera,
                    const SpotPointParams& params = {});

}  // namespace demoseg::hri
