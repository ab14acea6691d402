#include "demoseg/hri/dwell.hpp"

#include <string>

#include "demoseg/core/error.hpp"

namespace demoseg::hri {

void DwellParams::validate() const {
  auto bad = [](const std::string& what) { throw ParameterError("hri::DwellParams: " + what); };
  if (!(time_s >= 2.0 && time_s <= 3.0)) bad("time_s must be in 2..3 s (the paper's dwell), got " + std::to_string(time_s));
  if (!(radius_m >= 0.002 && radius_m <= 0.1)) bad("radius_m must be in 0.002..0.1 m, got " + std::to_string(radius_m));
  if (!(max_dropout_s >= 0 && max_dropout_s < time_s)) bad("max_dropout_s must be in 0..time_s");
  if (!(centre_window_s > 0 && centre_window_s < time_s)) bad("centre_window_s must be in (0, time_s)");
}

DwellDetector::DwellDetector(const DwellParams& params, Callback cb) : params_(params), callback_(std::move(cb)) {
  params_.validate();
}

void DwellDetector::reset() {
  history_.clear();
  blocked_ = false;
  released_t_ = -1e300;
  progress_ = 0;
}

std::optional<Waypoint> DwellDetector::update(double t, const std::optional<Eigen::Vector3d>& point, int frame) {
  progress_ = 0;
  // A dropout is the time *between* frames with a measurement: a gap between two measurements is a dropout
  // of that gap less one frame interval.
  if (last_update_t_ > -1e299 && t > last_update_t_) frame_dt_ = t - last_update_t_;
  last_update_t_ = t;
  const double max_gap = params_.max_dropout_s + frame_dt_;
  // Keep what a dwell can span, plus the dropout allowance at its start.
  while (!history_.empty() && history_.front().t < t - params_.time_s - 2.0 * params_.max_dropout_s - 0.5)
    history_.pop_front();
  if (!point) return std::nullopt;
  history_.push_back({t, *point});

  // Where the spot is now: the mean over the recent window (tremor averages out).
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  int n = 0;
  for (auto it = history_.rbegin(); it != history_.rend() && it->t >= t - params_.centre_window_s; ++it, ++n)
    centre += it->p;
  centre /= n;
  const double r2 = params_.radius_m * params_.radius_m;

  if (blocked_) {
    if ((centre - blocked_at_).squaredNorm() <= r2) return std::nullopt;
    blocked_ = false;  // the spot has left the last way-point: a new dwell may start from here on
    released_t_ = t;
  }
  // Walk back from now over the measurements within R of the current position; excursions outside R and
  // gaps are skipped while they stay shorter than max_dropout_s. A second walk uses the mean of the first
  // one's samples as the centre: the dwell's own centre, not the last 0.3 s of tremor.
  double start = t;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int samples = 0;
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      if (samples == 0) break;
      centre = sum / samples;
    }
    start = t;
    double last_in = t;
    sum.setZero();
    samples = 0;
    for (auto it = history_.rbegin(); it != history_.rend(); ++it) {
      const Sample& sm = *it;
      if (sm.t < released_t_) break;
      if (last_in - sm.t > max_gap) break;
      if ((sm.p - centre).squaredNorm() <= r2) {
        start = sm.t;
        last_in = sm.t;
        sum += sm.p;
        ++samples;
      }
    }
  }
  if (samples == 0) return std::nullopt;
  const double held = t - start;
  progress_ = std::min(1.0, held / params_.time_s);
  if (held < params_.time_s) return std::nullopt;
  Waypoint w;
  w.index = next_index_++;
  w.point = sum / samples;
  w.time_s = t;
  w.dwell_start_s = start;
  w.frame = frame;
  w.samples = samples;
  blocked_ = true;
  blocked_at_ = w.point;
  progress_ = 0;
  if (callback_) callback_(w);
  return w;
}

}  // namespace demoseg::hri
