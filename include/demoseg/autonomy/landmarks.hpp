#pragma once
// The tubes the survey fitted as landmarks for a pose (docs/autonomy.md, "Tube check"). Registration of a
// plane with brick courses on it has false minima along the wall: the wall's edges and holes move as it is
// demolished, and ICP aligns what is left of them to what was there (the 1.0 x 0.6 m wall, held-out seed 20:
// a re-survey chained 73 mm along the wall with 95 % inliers, and the arm later hit a tube it planned 1.5 cm
// clear of). A tube stands where it stood: under a right pose, a depth pixel on a tube's axis sees the tube's
// front; under a pose slid by more than its radius, it sees the wall behind it.
#include <vector>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"
#include "demoseg/robot/collision.hpp"

namespace demoseg::autonomy {

struct TubeCheckParams {
  double sample_step_m = 0.01;     ///< along each tube's axis
  double end_margin_m = 0.02;      ///< left off each fitted end (at least 2 radii): fitted extents are loose
  int min_samples = 20;            ///< fewer evaluable samples: no evidence either way
  /// A pose contradicts the tubes when more than this fraction of the evaluable samples see past the tube.
  double max_contradicted = 0.5;
  /// A shifted pose is accepted only if at most this fraction of its samples still see past the tube.
  double max_contradicted_shifted = 0.1;
  double search_m = 0.15;          ///< the along-wall shift searched either way
  double search_step_m = 0.002;
  /// With verifyOnTubes' `refine`, a consistent pose is refined within this either way to the best score's
  /// shift (0: not). The score's peak finds a slide to 3 mm against the true tubes
  /// (tests/autonomy/test_landmarks.cpp); in the loop, with the fitted tubes, 3 cm moved 351 relocations of
  /// the 1.0 x 0.6 m wall's seeds 1-12 by 4 mm (median) and left their true along-wall error where it was
  /// (median 3.0 mm against 2.5, max 24 against 28): off by default (docs/autonomy.md, session 21).
  double refine_m = 0.0;
  void validate() const;           ///< throws ParameterError naming the field
};

struct TubeCheck {
  int agree = 0;       ///< the pixel sees the tube's front (within the tube's radius, at least 8 mm)
  int contradict = 0;  ///< it sees farther: the wall or a hole where the tube should be
  int occluded = 0;    ///< it sees something in front of the tube: no evidence
  /// Agreement, peaked on the axis: each agreeing sample adds 1 - |depth error| / its decision depth, each
  /// contradicting one takes 1 away.
  double score = 0;
  int evaluable() const { return agree + contradict; }
  double contradictedFraction() const { return evaluable() > 0 ? double(contradict) / evaluable() : 0.0; }
};

/// Samples each tube's axis (model frame) and compares the depth it should have under `T_model_cam` with the
/// depth image. `shift_model` moves every tube by that vector first (the search below). With `across_of`
/// non-zero, tubes within 45 deg of it are left out: a slide along a tube keeps its axis on it.
TubeCheck checkTubes(const DepthImage& depth, const CameraIntrinsics& camera, const Pose& T_model_cam,
                     const std::vector<robot::Capsule>& tubes_model, const TubeCheckParams& params = {},
                     const Eigen::Vector3d& shift_model = Eigen::Vector3d::Zero(),
                     const Eigen::Vector3d& across_of = Eigen::Vector3d::Zero());

struct TubeVerdict {
  TubeCheck at_pose;             ///< the pose as given
  bool evidence = false;         ///< enough samples to judge
  bool consistent = true;        ///< no evidence, or at most max_contradicted of the samples contradict
  bool relocalised = false;      ///< inconsistent, and a shift along the wall agrees with the tubes
  bool refined = false;          ///< consistent, and a shift within refine_m agrees better
  double shift_m = 0;            ///< along `along_model`: move the camera by -shift_m * along_model
  TubeCheck at_shift;
};

/// Checks the pose on the tubes across the wall's along direction (vertical ones on a wall); if it contradicts
/// them, searches the shift along the wall (`along_model`, a unit
/// vector in the model frame) within +-search_m that agrees best (TubeCheck::score, the smallest shift of
/// the best). Relocalised when that shift leaves at most max_contradicted_shifted of its samples contradicted.
/// With `refine`, a consistent pose with evidence is refined the same way within refine_m.
TubeVerdict verifyOnTubes(const DepthImage& depth, const CameraIntrinsics& camera, const Pose& T_model_cam,
                          const std::vector<robot::Capsule>& tubes_model, const Eigen::Vector3d& along_model,
                          const TubeCheckParams& params = {}, bool refine = false);

}  // namespace demoseg::autonomy
