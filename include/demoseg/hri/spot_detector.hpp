#pragma once
// Laser-spot candidates in a registered RGB image (paper Sect. 5; docs/hri.md). A laser pointer on a matte
// wall overexposes the colour camera: the spot's core clips to white in every channel, and around it the
// scattered light of the laser's own colour (650 nm red, 532 nm green) forms a halo. So a candidate is a small,
// round blob of clipped pixels (brightness) whose surrounding ring has *gained* light of the laser's
// chromaticity relative to the background just outside it (saturation and local contrast of the added light).
// A specular highlight clips to white too, but the light it adds is white (no dominant channel) and on a
// cylinder it is a streak (not round); a red object is saturated but has no clipped core. Eigen only.
#include <vector>

#include <Eigen/Core>

#include "demoseg/core/image.hpp"

namespace demoseg::hri {

enum class PointerColour { Red, Green };
const char* toString(PointerColour c);

struct SpotParams {
  /// A pixel belongs to a core if its darkest channel is at least this (0..255): clipped to white.
  int core_min_level = 235;
  int min_area_px = 1;    ///< smallest core (a 1 mW pointer at 4 m still clips a pixel or two)
  int max_area_px = 400;  ///< larger clipped blobs are lamps, windows, reflections
  /// Shape of cores of at least `shape_min_area_px` pixels: sqrt(lambda_min / lambda_max) of the second
  /// moments (1 = round; a beam at 60 deg incidence gives 0.5) and the fill of the moment ellipse (area over
  /// 4 pi sqrt(lambda_1 lambda_2): about 1 for a solid ellipse, low for rings and branches).
  int shape_min_area_px = 6;
  double min_axis_ratio = 0.45;
  double min_fill = 0.6;
  /// Added light in the ring around the core, relative to the background annulus beyond the halo (levels,
  /// 0..255): the laser's channel must gain at least `halo_min_gain` more than either other channel, and
  /// `halo_dominance` times as much. White light (a specular highlight) adds about equally to all three.
  double halo_min_gain = 15.0;
  double halo_dominance = 1.25;
  /// Which pointers to accept; both by default.
  bool accept_red = true, accept_green = true;
  /// Throws ParameterError naming the bad field.
  void validate() const;
};

struct SpotCandidate {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  ///< core centroid, pixel coordinates (u right, v down)
  int area_px = 0;
  double axis_ratio = 1.0, fill = 1.0;
  Eigen::Vector3d halo_gain = Eigen::Vector3d::Zero();  ///< added light in the ring, per channel (R, G, B)
  PointerColour colour = PointerColour::Red;
};

/// Everything the detector looked at in one image, with the reason each blob was dropped.
struct SpotDetection {
  std::vector<SpotCandidate> spots;
  int blobs = 0;                 ///< clipped blobs examined
  int rejected_area = 0, rejected_shape = 0, rejected_halo = 0;
};

/// All laser-spot candidates in `rgb` (3-channel RGB). Throws ParameterError for a non-RGB image.
SpotDetection detectSpots(const RgbImage& rgb, const SpotParams& params = {});

}  // namespace demoseg::hri
