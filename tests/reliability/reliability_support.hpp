#pragma once
// Runs the propagator over a simulated sequence through the fault layer and scores every frame against the
// simulator's ground truth (tests and benchmarks/bench_soak share it).
#include <string>
#include <vector>

#include "demoseg/eval/metrics.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/registration/preprocess.hpp"
#include "demoseg/segmentation/propagator.hpp"
#include "demoseg/sim/faults.hpp"

namespace demoseg::test {

struct Outcome {
  std::size_t k = 0;
  FrameStatus status = FrameStatus::Ok;
  std::string message;
  bool faulted = false;       ///< a fault is active in this frame
  double angle_deg = 0.0;     ///< plane against the truth (NaN when no true wall pixel is seen)
  double offset_m = 0.0;
  double pose_err_m = 0.0;    ///< estimated camera pose (to frame 0) against the truth
  double dropped = 0.0, occluded = 0.0;  ///< what the fault layer did (fractions of the image)
  double odometry_sigmas = 0.0, blind = 0.0, in_front = 0.0, slide_m = 0.0;  ///< what the propagator measured
  bool flagged() const { return status == FrameStatus::Lost || status == FrameStatus::Degraded; }
  bool planeGood(double max_deg = 1.0, double max_m = 0.01) const {
    return angle_deg <= max_deg && offset_m <= max_m;  // NaN compares false: an unscored plane is not good
  }
};

inline std::vector<Outcome> runFaults(const io::Dataset& ds, const std::vector<sim::Fault>& faults,
                                      std::size_t frames, const std::string& variant = "odom-refined",
                                      double max_slide_m = -1) {
  PropagatorParams params = variantParams(variant);
  if (max_slide_m >= 0) params.max_slide_m = max_slide_m;  // < 0: the default
  Propagator prop(params);
  sim::FaultInjector inj(ds.camera(), faults);
  const Plane world = *ds.scene()->plane;
  std::vector<Outcome> out;
  Pose T0 = Pose::Identity();
  for (std::size_t k = 0; k < frames && k < ds.size(); ++k) {
    const sim::SequenceFrame f = inj.next(sim::loadFrame(ds, k));
    const FrameResult r = prop.process(f.depth, ds.camera(), f.odometry, f.timestamp);
    if (k == 0) T0 = f.truth;
    Outcome o;
    o.k = k;
    o.status = r.status;
    o.message = r.message;
    o.faulted = !f.faults.empty();
    o.dropped = f.dropped_fraction;
    o.occluded = f.occluded_fraction;
    o.odometry_sigmas = r.odometry_sigmas;
    o.blind = r.blind_fraction;
    o.in_front = r.occluded_fraction;
    o.slide_m = r.slide_m;
    const Plane truth = world.transformed(f.truth.inverse());
    const ScanView v = prepareScan(f.depth, ds.camera());
    const auto centre = eval::wallCentre(v, f.labels, truth);
    if (centre) {
      const auto e = eval::planeDisplacement(r.plane, truth, *centre);
      o.angle_deg = e.angle_deg;
      o.offset_m = e.offset_m;
    } else {
      o.angle_deg = o.offset_m = std::numeric_limits<double>::quiet_NaN();
    }
    o.pose_err_m = (r.pose.translation() - (T0.inverse() * f.truth).translation()).norm();
    out.push_back(o);
  }
  return out;
}

}  // namespace demoseg::test
