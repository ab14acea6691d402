#pragma once
// A Kinect v1 (PrimeSense structured light) depth camera with a registered RGB image. The depth error model
// follows Khoshelham & Elberink, "Accuracy and resolution of Kinect depth data for indoor mapping
// applications", Sensors 12(2), 2012: depth comes from the disparity d = f*b/z between the projected IR
// pattern and a reference, measured with 1/8-pixel sub-pixel steps; the random error of d is about constant,
// so the axial depth error grows as sigma_z = (z^2 / (f*b)) * sigma_d = 1.425e-3 * z^2 m (z in m).
// Everything else that makes a reading go missing is geometric and is simulated by ray casting: surfaces at
// grazing angles, depth discontinuities (the correlation window straddles two depths), the projector's
// shadow (a second ray from the surface to the projector) and out-of-range surfaces. See docs/simulator.md.
#include <cstdint>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"
#include "demoseg/sim/geometry.hpp"
#include "demoseg/sim/random.hpp"

namespace demoseg::sim {

struct KinectParams {
  CameraIntrinsics camera{640, 480, 580.0, 580.0, 319.5, 239.5, 5000.0};
  double baseline_m = 0.075;               ///< IR camera to IR projector, along the camera's +x axis
  double min_range_m = 0.5;                ///< nearest z with a reading (Kinect v1 default mode)
  double max_range_m = 4.0;                ///< farthest z with a reading
  double sigma_coeff_per_m = 1.425e-3;     ///< sigma_z = sigma_coeff_per_m * z^2 (Khoshelham & Elberink)
  double disparity_step_px = 1.0 / 8.0;    ///< sub-pixel disparity resolution; 0 disables quantization
  double grazing_start_deg = 70.0;         ///< incidence (camera or projector) where readings start to fail
  double grazing_limit_deg = 84.0;         ///< incidence beyond which there is never a reading
  double edge_disparity_px = 1.0;          ///< a 4-neighbour disparity jump above this is a depth edge
  double edge_dropout = 0.7;               ///< probability that a depth-edge pixel has no reading
  double random_dropout = 0.01;            ///< probability of a missing reading anywhere (speckle, IR noise)
  bool noise = true;                       ///< false renders ideal geometry (still range-limited, no dropouts)

  /// sigma_d, pixels: the constant disparity noise that gives sigma_z(z) = sigma_coeff_per_m * z^2.
  double disparityNoisePx() const { return sigma_coeff_per_m * camera.fx * baseline_m; }
  /// Depth change of one disparity step at depth z, metres (z^2 / (f b) * step).
  double quantizationStep(double z_m) const { return z_m * z_m / (camera.fx * baseline_m) * disparity_step_px; }
  /// Throws ParameterError naming the bad field.
  void validate() const;
};

/// One simulated snapshot, all images registered to the depth camera.
struct RenderedFrame {
  DepthImage depth;      ///< raw units (camera.depth_scale per metre), 0 = no reading
  RgbImage rgb;          ///< what the colour camera sees, registered to depth, also where depth is missing
  LabelImage labels;     ///< label of the surface measured at each pixel, 0 where depth is 0
  Image<float> true_z;   ///< noise-free z of the first surface along each pixel's ray, m (0 = nothing)
};

/// Renders the scene from `T_world_camera` (camera-to-world). All randomness comes from `rng`, consumed in
/// pixel order, so equal inputs give equal images.
RenderedFrame renderKinect(const Scene& scene, const Pose& T_world_camera, const KinectParams& params, Rng& rng);

}  // namespace demoseg::sim
