#pragma once
// Dwell way-points (paper Sect. 5: "pointing a certain spot of the wall for prolonged time (2-3 seconds)";
// docs/hri.md). A way-point forms when the spot has stayed within `radius_m` (in 3D, on the wall) of where it
// is now for `time_s`. Measurements outside the radius or missing for less than `max_dropout_s` (tremor
// excursions, a frame without a spot) do not break the dwell; a longer gap does. After a way-point the spot
// must leave the radius (its position averaged over `centre_window_s`) before the next one can form, so a
// long dwell gives one way-point. Each way-point calls the callback once.
#include <deque>
#include <functional>
#include <optional>

#include <Eigen/Core>

namespace demoseg::hri {

struct DwellParams {
  double radius_m = 0.015;         ///< R: how still the spot must stay, metres (3D)
  double time_s = 2.5;             ///< T: how long, seconds; 2..3 s (the paper's 2-3 s)
  double max_dropout_s = 0.2;      ///< gaps (no spot, or outside R) shorter than this are tolerated
  double centre_window_s = 0.3;    ///< "where the spot is now": the mean over this recent time
  /// Throws ParameterError naming the bad field (T outside 2..3 s, R outside 2 mm..10 cm, ...).
  void validate() const;
};

struct Waypoint {
  int index = 0;                                    ///< 0, 1, 2, ... in the order they formed
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< mean of the dwell's measurements, camera frame
  double time_s = 0;                                ///< when it formed (the acknowledgement)
  double dwell_start_s = 0;                         ///< first measurement of the dwell
  int frame = -1;                                   ///< frame index it formed in
  int samples = 0;                                  ///< measurements averaged
};

class DwellDetector {
 public:
  using Callback = std::function<void(const Waypoint&)>;
  explicit DwellDetector(const DwellParams& params = {}, Callback on_waypoint = {});
  /// One frame: the spot's 3D point, or nullopt when there is none. Returns the way-point if one formed.
  std::optional<Waypoint> update(double t_s, const std::optional<Eigen::Vector3d>& point, int frame = -1);
  /// Progress of the current dwell, 0..1 (for feedback), 0 when blocked or idle.
  double progress() const { return progress_; }
  int waypoints() const { return next_index_; }
  void reset();

 private:
  struct Sample {
    double t;
    Eigen::Vector3d p;
  };
  DwellParams params_;
  Callback callback_;
  std::deque<Sample> history_;
  bool blocked_ = false;
  Eigen::Vector3d blocked_at_ = Eigen::Vector3d::Zero();
  double released_t_ = -1e300;  ///< samples before this belong to the previous way-point
  int next_index_ = 0;
  double progress_ = 0;
  double last_update_t_ = -1e300, frame_dt_ = 0;  ///< the frame interval, from the calls to update()
};

}  // namespace demoseg::hri
