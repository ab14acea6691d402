// `demoseg bench --planning [--queries N] [--iterations N] [--seed S] [--json FILE]`: the low-level planning
// benchmark of issue 7 (SBL vs RRTConnect on the same deterministic queries on the mock-up wall and its tubes).
#include "bench_planning.hpp"

#include <fstream>
#include <iostream>

#include "demoseg/core/error.hpp"
#include "demoseg/planning/benchmark.hpp"
#include "demoseg/sim/scenario.hpp"
#include "progress.hpp"

namespace demoseg::tool {

void addPlanningBenchOptions(CLI::App* bench, const std::shared_ptr<PlanningBenchOptions>& o) {
  bench->add_flag("--planning", o->enabled,
                  "instead of Table 1: SBL vs RRTConnect on the same arm-planning queries (no DATASET)");
  bench->add_option("--queries", o->queries, "--planning: number of queries (default 100)")->check(CLI::PositiveNumber);
  bench->add_option("--iterations", o->iterations, "--planning: planner iterations per query (default 20000)")
      ->check(CLI::PositiveNumber);
}

int runPlanningBenchCommand(const PlanningBenchOptions& o, std::uint64_t seed, const std::string& json) {
  planning::PlanningBenchParams p;
  p.queries = o.queries;
  p.seed = seed;
  p.planner.max_iterations = o.iterations;
  planning::WallScene scene;
  scene.tubes = sim::makeScenario("mockup", 1)->obstacles();
  ProgressBar bar("bench planning", std::size_t(p.queries) * p.planners.size());
  const auto r = planning::runPlanningBench(scene, p, [&bar](int done, int) { bar.update(std::size_t(done)); });
  bar.done();
  std::cout << planning::planningBenchText(r);
  if (!json.empty()) {
    std::ofstream out(json);
    if (!out) throw OutputError(json + ": cannot write");
    out << planning::planningBenchJson(r, p) << "\n";
  }
  const auto& sbl = r.runs.front();
  std::cout << "bench --planning: " << r.queries.size() << " queries, SBL " << sbl.successes << "/" << r.queries.size()
            << " solved, median " << sbl.median_ms << " ms" << (json.empty() ? "" : ", JSON in " + json) << "\n";
  return 0;
}

}  // namespace demoseg::tool
