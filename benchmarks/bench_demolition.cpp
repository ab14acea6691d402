// The closed-loop demolition on seeds 1..N of the mock-up (issue 7, item 7), against ground truth. Prints one
// row per seed and the aggregate against the targets; writes each run folder under --out if given.
//   bench_demolition [seeds=10] [out_dir]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "demoseg/autonomy/demolition.hpp"
#include "demoseg/autonomy/report.hpp"
#include "demoseg/autonomy/sim_robot.hpp"
#include "machine.hpp"

using namespace demoseg;

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 10;
  const std::string out = argc > 2 ? argv[2] : "";
  if (seeds <= 0) {
    std::fprintf(stderr, "bench_demolition: seeds must be > 0\n");
    return 2;
  }
  std::printf("bench_demolition: %d seeds of the mock-up, one thread, %s\n", seeds, bench::cpuModel().c_str());
  std::printf("%4s %-8s %7s %9s %6s %10s %12s %12s %10s %10s\n", "seed", "status", "pushes", "bricks", "coll",
              "prog.err", "area.err.max", "area.err.med", "step.med", "step.p95");
  int collisions = 0, bad_status = 0;
  double worst_prog = 0, worst_area = 0, min_frac = 1;
  std::vector<double> step_med, step_p95;
  for (int seed = 1; seed <= seeds; ++seed) {
    autonomy::SimRobotParams sp;
    sp.seed = std::uint64_t(seed);
    autonomy::SimRobot robot(sp);
    autonomy::DemolitionParams dp;
    dp.seed = std::uint64_t(seed);
    autonomy::DemolitionLoop loop(robot, dp, &robot);
    loop.onStep({}, false);
    const autonomy::DemolitionReport rep = loop.run();
    const autonomy::DemolitionSummary s = autonomy::summarize(rep, &robot);
    if (!out.empty()) autonomy::writeRunFolder(out + "/seed" + std::to_string(seed), rep, s, "mockup, seed " + std::to_string(seed));
    std::printf("%4d %-8s %7d %4d/%-4d %6d %8.2fpp %11.1f%% %11.1f%% %8.0fms %8.0fms\n", seed, s.status.c_str(), s.steps,
                s.demolished_bricks, s.removable_bricks, s.collisions, s.progress_error_max_pp, s.push_area_error_max_pct,
                s.push_area_error_median_pct, s.step_time_median_ms, s.step_time_p95_ms);
    std::fflush(stdout);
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
  return 0;
}
