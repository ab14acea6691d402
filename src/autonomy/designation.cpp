#include "demoseg/autonomy/designation.hpp"

#include <time.h>

#include <algorithm>

namespace demoseg::autonomy {

namespace {
double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double polylineDistance(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& line) {
  double best = 1e9;
  for (std::size_t i = 1; i < line.size(); ++i) {
    const Eigen::Vector3d ab = line[i] - line[i - 1];
    const double t = std::clamp((p - line[i - 1]).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
    best = std::min(best, (line[i - 1] + t * ab - p).norm());
  }
  return best;
}
}  // namespace

Designated toDesignated(const std::vector<hri::SequenceResult>& sequences) {
  Designated d;
  for (const hri::SequenceResult& s : sequences) {
    if (!s.primitive) {
      d.rejected.push_back(std::string(hri::toString(s.status)) + ": " + s.message);
      continue;
    }
    const hri::DesignatedPrimitive& p = *s.primitive;
    if (p.kind == hri::PrimitiveKind::WalledInTube) {
      const auto caps = p.capsules();
      d.tubes.insert(d.tubes.end(), caps.begin(), caps.end());
    } else {
      d.no_go.push_back(p.points);
    }
    for (const hri::Waypoint& w : s.waypoints) d.waypoints.push_back(w.point);
  }
  return d;
}

double tubeAxisError(const hri::DesignatedPrimitive& tube, const sim::DesignationEpisode& episode) {
  const Pose T_cw = episode.camera().inverse();
  double best = 1e9;
  for (const sim::WalledInTube& t : episode.walledInTubes()) {
    std::vector<Eigen::Vector3d> axis;
    for (const auto& a : t.axis) axis.push_back(T_cw * a);
    double worst = 0;
    const auto& q = tube.points;
    if (q.size() == 1) worst = polylineDistance(q[0], axis);
    for (std::size_t i = 1; i < q.size(); ++i)
      for (double u = 0; u <= 1.0 + 1e-9; u += 0.05) worst = std::max(worst, polylineDistance(q[i - 1] + u * (q[i] - q[i - 1]), axis));
    best = std::min(best, worst);
  }
  return best;
}

DesignationRun runDesignation(const sim::DesignationEpisode& episode, const hri::DesignatorParams& params,
                              const std::function<void(const hri::Waypoint&)>& on_waypoint) {
  DesignationRun run;
  const double cpu0 = threadCpuMs();
  hri::Designator designator(episode.intrinsics(), params, on_waypoint);
  RgbImage rgb;
  for (int k = 0; k < episode.frames(); ++k) {
    episode.render(k, &rgb);
    const hri::DesignationFrame f = designator.process(k, episode.time(k), rgb, episode.depth(k));
    run.spot_frames += f.spot.ok() ? 1 : 0;
  }
  designator.finish();
  run.cpu_ms = threadCpuMs() - cpu0;
  run.frames = episode.frames();
  run.waypoints = designator.waypoints();
  run.sequences = designator.sequences();
  run.designated = toDesignated(run.sequences);
  for (const auto& s : run.sequences) {
    if (s.primitive && s.primitive->kind == hri::PrimitiveKind::WalledInTube) run.tube_axis_error_m.push_back(tubeAxisError(*s.primitive, episode));
  }
  run.true_tubes = int(episode.walledInTubes().size());
  return run;
}

}  // namespace demoseg::autonomy
