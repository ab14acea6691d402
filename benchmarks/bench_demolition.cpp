// The closed-loop demolition on seeds 1..N of the mock-up (issue 7, item 7), against ground truth. Prints one
// row per seed and the aggregate against the targets; writes each run folder under --out if given.
//   bench_demolition [seeds=10] [out_dir] [--walled-in | --designation]
// --walled-in: each wall hides a walled-in tube (issue 8) the loop is not told about; --designation: the
// supervisor designates it (and a no-go region) with the laser first. Both add the pushes in front of it and,
// with the designation, the designated axis' error against the truth.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "demoseg/autonomy/demolition.hpp"
#include "demoseg/autonomy/designation.hpp"
#include "demoseg/autonomy/report.hpp"
#include "demoseg/autonomy/sim_robot.hpp"
#include "machine.hpp"

using namespace demoseg;

int main(int argc, char** argv) {
  bool walled_in = false, designation = false;
  std::vector<std::string> pos;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--walled-in") walled_in = true;
    else if (a == "--designation") walled_in = designation = true;
    else pos.push_back(a);
  }
  const int seeds = pos.size() > 0 ? std::atoi(pos[0].c_str()) : 10;
  const std::string out = pos.size() > 1 ? pos[1] : "";
  if (seeds <= 0) {
    std::fprintf(stderr, "bench_demolition: seeds must be > 0\n");
    return 2;
  }
  std::printf("bench_demolition: %d seeds of the mock-up%s, one thread, %s\n", seeds,
              designation ? " with a designated walled-in tube" : walled_in ? " with a walled-in tube, not designated" : "",
              bench::cpuModel().c_str());
  std::printf("%4s %-8s %7s %9s %6s %10s %12s %12s %10s %10s", "seed", "status", "pushes", "bricks", "coll",
              "prog.err", "area.err.max", "area.err.med", "step.med", "step.p95");
  if (walled_in) std::printf(" %8s", "wi.push");
  if (designation) std::printf(" %9s %6s %8s %8s", "axis.err", "no-go", "refused", "hri.cpu");
  std::printf("\n");
  int walled_in_pushes = 0;
  double worst_axis = 0;
  int collisions = 0, bad_status = 0;
  double worst_prog = 0, worst_area = 0, min_frac = 1;
  std::vector<double> step_med, step_p95;
  for (int seed = 1; seed <= seeds; ++seed) {
    autonomy::SimRobotParams sp;
    sp.seed = std::uint64_t(seed);
    sp.wall.walled_in_tubes = walled_in ? 1 : 0;
    autonomy::SimRobot robot(sp);
    autonomy::DemolitionParams dp;
    dp.seed = std::uint64_t(seed);
    autonomy::DemolitionLoop loop(robot, dp, &robot);
    loop.onStep({}, false);
    std::optional<autonomy::DesignationRun> d;
    if (designation) {
      loop.onSurvey([&](const autonomy::Snapshot&) {
        const sim::DesignationEpisode e = robot.designationEpisode();
        d = autonomy::runDesignation(e);
        loop.addDesignated(d->designated);
      });
    }
    const autonomy::DemolitionReport rep = loop.run();
    const autonomy::DemolitionSummary s = autonomy::summarize(rep, &robot);
    if (!out.empty()) autonomy::writeRunFolder(out + "/seed" + std::to_string(seed), rep, s, "mockup, seed " + std::to_string(seed));
    std::printf("%4d %-8s %7d %4d/%-4d %6d %8.2fpp %11.1f%% %11.1f%% %8.0fms %8.0fms", seed, s.status.c_str(), s.steps,
                s.demolished_bricks, s.removable_bricks, s.collisions, s.progress_error_max_pp, s.push_area_error_max_pct,
                s.push_area_error_median_pct, s.step_time_median_ms, s.step_time_p95_ms);
    if (walled_in) std::printf(" %8d", robot.walledInPushes());
    if (d) {
      double axis = d->tube_axis_error_m.empty() ? -1 : 0;
      for (double e : d->tube_axis_error_m) axis = std::max(axis, e);
      if (d->tube_axis_error_m.size() != std::size_t(d->true_tubes)) axis = -1;  // a tube not designated
      worst_axis = axis < 0 ? 1e9 : std::max(worst_axis, axis);
      std::printf(" %7.1fmm %6zu %8zu %6.0fms", 1e3 * axis, rep.designated.no_go.size(), d->designated.rejected.size(),
                  d->cpu_ms);
    } else if (designation) {
      std::printf(" %9s", "none");
      worst_axis = 1e9;
    }
    std::printf("\n");
    std::fflush(stdout);
    walled_in_pushes += walled_in ? robot.walledInPushes() : 0;
    collisions += s.collisions;
    bad_status += s.status != "done";
    worst_prog = std::max(worst_prog, s.progress_error_max_pp);
    worst_area = std::max(worst_area, s.push_area_error_max_pct);
    min_frac = std::min(min_frac, s.demolished_fraction);
    step_med.push_back(s.step_time_median_ms);
    step_p95.push_back(s.step_time_p95_ms);
  }
  std::sort(step_med.begin(), step_med.end());
  std::sort(step_p95.begin(), step_p95.end());
  std::printf("bench_demolition: collisions %d (target 0); runs not done %d; demolished/removable min %.1f %% "
              "(target >= 95 %%); progress error max %.2f pp (target <= 3); push area error max %.1f %% (target <= 10); "
              "step time median of medians %.0f ms, max p95 %.0f ms (perception + planning CPU)\n",
              collisions, bad_status, 100 * min_frac, worst_prog, worst_area, step_med[step_med.size() / 2],
              step_p95.back());
  if (walled_in) {
    std::printf("bench_demolition: pushes in front of the walled-in tube %d%s", walled_in_pushes,
                designation ? " (target 0)" : " (not designated: the loop cannot see it)");
    if (designation) std::printf("; designated axis error max %.1f mm (target <= 15)", 1e3 * worst_axis);
    std::printf("\n");
  }
  return 0;
}
