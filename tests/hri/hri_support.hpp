#pragma once
// Shared by the hri tests: a simulated designation episode run through the whole pipeline, and the ground
// truth figures the tests assert (docs/hri.md, "Measured").
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "demoseg/hri/designator.hpp"
#include "demoseg/sim/designation.hpp"

namespace hri_test {

using namespace demoseg;

struct Run {
  std::unique_ptr<sim::DesignationEpisode> episode;
  std::vector<hri::DesignationFrame> frames;
  std::vector<hri::Waypoint> waypoints;
  std::vector<hri::SequenceResult> sequences;
  int callbacks = 0;
};

inline Run runEpisode(std::uint64_t seed, int frames, const sim::DesignationParams& sp = {},
                      const hri::DesignatorParams& hp = {}) {
  Run r;
  r.episode = std::make_unique<sim::DesignationEpisode>(seed, frames, sp);
  hri::Designator d(r.episode->intrinsics(), hp, [&r](const hri::Waypoint&) { ++r.callbacks; });
  RgbImage rgb;
  for (int k = 0; k < r.episode->frames(); ++k) {
    r.episode->render(k, &rgb);
    r.frames.push_back(d.process(k, r.episode->time(k), rgb, r.episode->depth(k)));
  }
  d.finish();
  r.waypoints = d.waypoints();
  r.sequences = d.sequences();
  return r;
}

/// Cached default-parameter runs (several tests read the same episodes).
inline const Run& defaultRun(std::uint64_t seed, int laser = -1) {
  static std::map<std::pair<std::uint64_t, int>, Run> cache;
  auto it = cache.find({seed, laser});
  if (it == cache.end()) {
    sim::DesignationParams sp;
    sp.laser = laser;
    it = cache.emplace(std::make_pair(seed, laser), runEpisode(seed, 900, sp)).first;
  }
  return it->second;
}

struct SpotFigures {
  int visible = 0, found = 0, absent = 0, false_spots = 0;
  std::vector<double> errors_m;  ///< 3D error where the spot was found with a point
  double median_error_m() const {
    if (errors_m.empty()) return 1e9;
    std::vector<double> e = errors_m;
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    return e[e.size() / 2];
  }
};

/// A spot counts as found if the reported pixel is within 2 px of the true one.
inline SpotFigures spotFigures(const Run& r) {
  SpotFigures f;
  for (std::size_t k = 0; k < r.frames.size(); ++k) {
    const auto& truth = r.episode->truth(static_cast<int>(k));
    const auto& s = r.frames[k].spot;
    const bool reported = s.status != hri::SpotStatus::NoSpot && s.status != hri::SpotStatus::MultipleSpots &&
                          s.status != hri::SpotStatus::Unconfirmed;
    if (truth.visible) {
      ++f.visible;
      if (reported && (s.pixel - truth.pixel).norm() <= 2.0) {
        ++f.found;
        if (s.ok()) f.errors_m.push_back((s.point - truth.camera).norm());
      }
    } else {
      ++f.absent;
      if (reported || s.status == hri::SpotStatus::MultipleSpots) ++f.false_spots;
    }
  }
  return f;
}

struct DwellFigures {
  int dwells = 0, exactly_one = 0, in_transit = 0, far = 0, late_or_early = 0;
  double worst_error_m = 0, worst_ack_offset_s = 0;
};

/// Way-points against the complete dwells: each assigned to the dwell whose [start, end + 0.2 s] holds it.
inline DwellFigures dwellFigures(const Run& r, double T) {
  DwellFigures f;
  const auto& dwells = r.episode->dwells();
  std::vector<int> count(dwells.size(), 0);
  for (const auto& w : r.waypoints) {
    int owner = -1;
    for (std::size_t i = 0; i < dwells.size(); ++i)
      if (w.time_s >= dwells[i].start_s && w.time_s <= dwells[i].end_s + 0.2) owner = static_cast<int>(i);
    if (owner < 0) {
      ++f.in_transit;
      continue;
    }
    ++count[owner];
    const auto& d = dwells[owner];
    const double err = (w.point - d.target_camera).norm();
    f.worst_error_m = std::max(f.worst_error_m, err);
    if (err > 0.01) ++f.far;
    const double ack = w.time_s - d.start_s - T;
    if (std::abs(ack) > std::abs(f.worst_ack_offset_s)) f.worst_ack_offset_s = ack;
    if (std::abs(ack) > 0.1) ++f.late_or_early;
  }
  for (std::size_t i = 0; i < dwells.size(); ++i) {
    if (!dwells[i].complete) continue;
    ++f.dwells;
    f.exactly_one += count[i] == 1;
  }
  return f;
}

/// Distance from p to the polyline.
inline double polylineDistance(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& line) {
  double best = 1e9;
  for (std::size_t i = 1; i < line.size(); ++i) {
    const Eigen::Vector3d ab = line[i] - line[i - 1];
    const double t = std::clamp((p - line[i - 1]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (line[i - 1] + t * ab - p).norm());
  }
  return best;
}

}  // namespace hri_test
