#pragma once
// Task progress (paper Sect. 4.6): the fraction of the initial wall area demolished, per step and
// cumulatively, and a front-view map of the intact, demolished and obstacle regions, all on the wall plane
// of frame 0.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "demoseg/change/diff.hpp"
#include "demoseg/core/image.hpp"

namespace demoseg::change {

struct ProgressParams {
  double cell_m = 0.01;       ///< map cell on the wall plane; use the diff's voxel_m. > 0
  /// Points within this distance of the plane are wall; farther in front, obstacles (tubes on the wall are
  /// 2-5 cm in front of it; the Kinect's noise at 2 m is 6 mm). > 0
  double wall_band_m = 0.02;
  void validate(const std::string& where) const;
};

struct StepProgress {
  double area_m2 = 0.0;             ///< demolished in this step
  double fraction = 0.0;            ///< area_m2 / initial wall area
  /// The initial wall's demolished area: the steps' face areas (DiffResult::face_area_m2) summed, each the
  /// before surface a step took off the wall plane, so a place is counted when it leaves the face and never
  /// again; with any unorganized step, the union of all steps' demolished cells instead.
  double cumulative_area_m2 = 0.0;
  double cumulative_fraction = 0.0;
};

/// Accumulates diffs on frame 0's wall plane. The progress counts each step's face area: what left the face
/// in that step, judged in its own before frame, so an excavation deepened twice in the same place does not
/// count its area twice, and no step's cells need to meet another's on a common grid. The map for the front
/// view (and the progress of unorganized scans, which have no footprints) is the union of the steps' cells:
/// demolished fractions of a cell add up over steps (two bricks removed in two steps each cover half of a
/// shared cell) and are clipped at 1. That union reads low wherever steps' grids meet off by a fraction of
/// a cell, a shift no two base poses avoid: 2-3 % of the mock-up's wall over its 19 sub-tasks.
class ProgressTracker {
 public:
  /// `plane0`: the wall plane in frame 0. Throws ParameterError for bad params.
  ProgressTracker(const Plane& plane0, ProgressParams params = {});
  /// The initial wall: its area is the number of cells holding wall points (within wall_band_m of the
  /// plane) times the cell area. `frame0` must be in frame 0's coordinates. Throws DataError if it has no
  /// wall point.
  void setInitial(const Scan& frame0);
  /// Adds one step's diff, computed in the frame `before` whose pose in frame 0 is T_0_before.
  StepProgress addStep(const DiffResult& diff, const Pose& T_0_before);

  double initialWallArea() const { return initial_area_m2_; }
  /// Front view as seen from frame 0's camera: grey intact wall, red demolished (cell >= 50 % demolished),
  /// green obstacles, black unobserved; one pixel per cell, scaled up by an integer factor to >= 400 px wide.
  RgbImage frontView() const;

 private:
  enum Kind : std::uint8_t { kUnknown = 0, kWallCell = 1, kObstacleCell = 2 };
  std::uint64_t key(const Eigen::Vector3d& p) const;

  PlaneBasis basis_;
  Plane plane_;
  ProgressParams params_;
  double initial_area_m2_ = 0.0;
  double face_area_m2_ = 0.0;  // the steps' face areas, summed
  bool faces_ = true;          // every step so far measured its face area (organized scans)
  std::map<std::uint64_t, std::uint8_t> kind_;      // ordered: deterministic iteration for the image
  std::map<std::uint64_t, double> demolished_;      // cumulative fraction per cell
};

}  // namespace demoseg::change
