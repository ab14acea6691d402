#include "demoseg/hri/tracker.hpp"

#include <string>

#include "demoseg/core/error.hpp"

namespace demoseg::hri {

const char* toString(SpotStatus s) {
  switch (s) {
    case SpotStatus::Ok: return "ok";
    case SpotStatus::NoSpot: return "no_spot";
    case SpotStatus::NoDepth: return "no_depth";
    case SpotStatus::OutOfRange: return "out_of_range";
    case SpotStatus::MultipleSpots: return "multiple_spots";
    case SpotStatus::Unconfirmed: return "unconfirmed";
  }
  return "?";
}

void TrackerParams::validate() const {
  if (!(gate_px > 0) || !(gate_growth_px_per_s >= 0) || !(track_lost_s > 0))
    throw ParameterError("hri::TrackerParams: gate_px and track_lost_s must be > 0, gate_growth_px_per_s >= 0");
}

SpotTracker::SpotTracker(const TrackerParams& params, const SpotPointParams& point_params)
    : params_(params), point_params_(point_params) {
  params_.validate();
  point_params_.validate();
}

void SpotTracker::reset() {
  track_ = -1;
  tentative_.reset();
}

TrackedSpot SpotTracker::update(double t, const SpotDetection& det, const DepthImage& depth,
                                const CameraIntrinsics& camera) {
  TrackedSpot out;
  out.candidates = static_cast<int>(det.spots.size());
  if (track_ >= 0 && t - last_t_ > params_.track_lost_s) track_ = -1;
  if (tentative_ && t - tentative_t_ > 0.1) tentative_.reset();
  if (det.spots.empty()) return out;
  if (det.spots.size() > 1) {
    // Two pointers, or a reflection as bright as the spot: nothing says which one the supervisor means.
    out.status = SpotStatus::MultipleSpots;
    return out;
  }
  const SpotCandidate& c = det.spots.front();
  out.pixel = c.pixel;
  out.colour = c.colour;
  if (track_ >= 0) {
    const double gate = params_.gate_px + params_.gate_growth_px_per_s * (t - last_t_);
    if ((c.pixel - last_pixel_).norm() > gate) {
      const bool confirmed = tentative_ && (c.pixel - *tentative_).norm() <= params_.gate_px;
      if (!confirmed) {
        tentative_ = c.pixel;
        tentative_t_ = t;
        out.status = SpotStatus::Unconfirmed;
        return out;
      }
      track_ = -1;  // a confirmed jump: the supervisor re-aimed
    }
  }
  tentative_.reset();
  if (track_ < 0) track_ = next_track_++;
  last_t_ = t;
  last_pixel_ = c.pixel;
  out.track = track_;
  const SpotPoint sp = spotPoint(c.pixel, depth, camera, point_params_);
  out.point = sp.point;
  out.normal = sp.normal;
  out.status = sp.status == SpotPointStatus::Ok       ? SpotStatus::Ok
               : sp.status == SpotPointStatus::NoDepth ? SpotStatus::NoDepth
                                                      : SpotStatus::OutOfRange;
  return out;
}

}  // namespace demoseg::hri
