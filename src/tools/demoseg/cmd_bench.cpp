// `demoseg bench DATASET [--variant V ...] --json FILE --report DIR`: the paper's Table 1 on a dataset, each
// variant's row next to the paper's figures, per-frame results as JSON, the table as Markdown, and Fig. 9
// (refined vs naive without feedback, per frame) as PNG plots.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "demoseg/core/error.hpp"
#include <sys/resource.h>

#include "demoseg/eval/benchmark.hpp"
#include "demoseg/eval/pcl_pipeline.hpp"
#include "demoseg/eval/report.hpp"
#include "demoseg/io/plot.hpp"
#include "demoseg/io/png.hpp"
#include "progress.hpp"
#include "bench_planning.hpp"  // --planning (issue 7)

namespace fs = std::filesystem;

namespace demoseg::tool {
namespace {

struct BenchCmd {
  std::string dataset, json, report;
  std::vector<std::string> variants;
  std::size_t frames = 0;
  std::uint64_t seed = 42;
  bool no_ransac = false;
  bool no_slide = false;
  bool compare_pcl = false;
  int threads = 1;
};

int runBench(const BenchCmd& o) {
  const auto ds = io::Dataset::open(o.dataset);
  std::vector<std::string> variants = o.variants;
  if (variants.empty()) variants = o.compare_pcl ? std::vector<std::string>{"odom-refined"} : variantNames();
  const std::size_t n = o.frames ? std::min(o.frames, ds.size()) : ds.size();
  auto options = [&](ProgressBar& bar, int threads) {
    eval::BenchOptions opt;
    opt.max_frames = o.frames;
    opt.seed = o.seed;
    opt.ransac_truth = !o.no_ransac;
    opt.slide_search = !o.no_slide;
    opt.threads = threads;
    opt.progress = [&bar](std::size_t d, std::size_t) { bar.update(d); };
    if (!o.report.empty()) opt.keep_frames = {0, n / 2, n - 1};
    return opt;
  };
  std::vector<eval::VariantScore> scores, scaling;
  for (const auto& v : variants) {
    ProgressBar bar("bench " + v, n);
    scores.push_back(eval::runVariant(ds, v, options(bar, 1)));
    bar.done();
  }
  // --threads N: the same variants again on N threads, for the scaling rows.
  if (o.threads > 1)
    for (const auto& v : variants) {
      ProgressBar bar("bench " + v + " x" + std::to_string(o.threads), n);
      scaling.push_back(eval::runVariant(ds, v, options(bar, o.threads)));
      bar.done();
    }
  std::vector<eval::VariantScore> reference;
  if (o.compare_pcl)
    for (const auto kind : {eval::PclPipelineKind::Defaults, eval::PclPipelineKind::Tuned}) {
      ProgressBar bar(std::string("bench ") + eval::toString(kind), n);
      eval::PclReferencePipeline pipeline(kind, o.seed);
      eval::BenchOptions opt = options(bar, 1);
      opt.keep_frames.clear();
      reference.push_back(eval::runPclPipeline(ds, pipeline, opt));
      bar.done();
    }
  std::cout << eval::table1Text(scores, o.dataset);
  std::vector<eval::VariantScore> speed = scores;
  speed.insert(speed.end(), scaling.begin(), scaling.end());
  speed.insert(speed.end(), reference.begin(), reference.end());
  std::cout << "\nSpeed (one thread unless the threads column says otherwise; time from the decoded depth image "
               "to labels and primitives):\n"
            << eval::speedTableText(speed);
  if (!o.json.empty()) eval::writeBenchJson(o.json, speed, o.dataset);
  if (!o.report.empty()) {
    eval::writeBenchReport(o.report, scores, o.dataset);
    if (speed.size() > scores.size()) eval::writeBenchJson((fs::path(o.report) / "bench.json").string(), speed, o.dataset);
    // Front views of the first, middle and last frames for each variant: what the robot believes.
    for (const auto& s : scores) {
      std::vector<RgbImage> views;
      std::vector<std::string> captions;
      for (const auto& r : s.kept) {
        const auto rgb = ds.rgb(r.index);
        views.push_back(eval::renderSegmentation(r, ds.camera(), rgb ? &*rgb : nullptr));
        captions.push_back(s.variant + ", frame " + std::to_string(r.index));
      }
      if (!views.empty())
        io::writePngRgb((fs::path(o.report) / ("front_" + s.variant + ".png")).string(),
                        io::renderPanels(views, static_cast<int>(views.size()), captions));
    }
  }
  int lost = 0;
  for (const auto& s : scores) lost += s.lost;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::cout << "bench: peak resident memory " << usage.ru_maxrss / 1024 << " MB\n";
  std::cout << "bench: " << speed.size() << " runs on " << ds.size() << " frames of " << o.dataset << ", "
            << lost << " lost frames in all" << (o.report.empty() ? "" : ", report in " + o.report) << "\n";
  return 0;
}

}  // namespace

void addBench(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("bench", "Reproduce the paper's Table 1 and Fig. 9 on a dataset");
  auto o = std::make_shared<BenchCmd>();
  cmd->add_option("dataset", o->dataset, "dataset folder (not with --planning)");
  cmd->add_option("--variant", o->variants, "variants to run (default: all four)")->check(CLI::IsMember(variantNames()));
  cmd->add_option("--json", o->json, "write per-frame and summary results as JSON");
  cmd->add_option("--report", o->report, "write table1.md, fig9_*.png and bench.json into this folder");
  cmd->add_option("--frames", o->frames, "only the first N frames")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", o->seed, "seed of every randomized stage");
  cmd->add_flag("--no-ransac-truth", o->no_ransac, "skip the paper's RANSAC ground truth");
  cmd->add_flag("--no-slide-search", o->no_slide,
                "ablation: without the propagator's in-plane re-localisation (PropagatorParams::max_slide_m = 0)");
  cmd->add_flag("--compare-pcl", o->compare_pcl,
                "also run the same frames through the PCL-defaults and the tuned PCL reference pipelines, and print "
                "the speed ratios (variants default to odom-refined)");
  cmd->add_option("--threads", o->threads, "also run the variants on N threads, for the scaling")
      ->check(CLI::Range(1, 64));
  auto planning = std::make_shared<PlanningBenchOptions>();
  addPlanningBenchOptions(cmd, planning);
  cmd->callback([&run, o, planning] {
    if (planning->enabled) {
      run = [o, planning] { return runPlanningBenchCommand(*planning, o->seed, o->json); };
      return;
    }
    if (o->dataset.empty()) throw CLI::RequiredError("dataset");
    run = [o] { return runBench(*o); };
  });
}

}  // namespace demoseg::tool
