// `demoseg simulate`: writes a simulated dataset of the paper's mock-up (or an excavation) with full ground
// truth (issue 3, docs/simulator.md).
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "demoseg/sim/simulate.hpp"
#include "demoseg/sim/scenario.hpp"

namespace demoseg::tool {

void addSimulate(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("simulate", "Simulate a Kinect v1 on the youBot in front of the brick-wall mock-up "
                                             "(or an excavated wall) and write a dataset folder with ground truth");
  struct Options {
    sim::SimulateParams p;
    int frames = 0;
    bool quiet = false;
  };
  auto o = std::make_shared<Options>();
  std::string names;
  for (const auto& n : sim::scenarioNames()) names += (names.empty() ? "" : ", ") + n;
  cmd->add_option("--scenario", o->p.scenario, "scenario: " + names)->capture_default_str();
  auto* frames = cmd->add_option("--frames", o->frames, "number of snapshots (default: mockup 30, excavation 12, volume-pair 2)");
  cmd->add_option("--seed", o->p.seed, "random seed (noise, odometry, demolition order)")->capture_default_str();
  cmd->add_option("--out", o->p.out, "dataset folder to write")->required();
  cmd->add_flag("--overwrite", o->p.overwrite, "replace a dataset already in --out (only its own files)");
  cmd->add_option("--preview", o->p.preview, "also write a PNG mosaic (RGB / depth / labels) of some frames");
  cmd->add_option("--preview-frames", o->p.preview_frames, "frames in the mosaic (default: first, middle, last)")
      ->delimiter(',');
  cmd->add_flag("--quiet", o->quiet, "print only the summary line");
  cmd->callback([&run, o, frames] {
    if (frames->count() > 0) o->p.frames = o->frames;
    run = [o] {
      const auto r = sim::simulate(o->p, [o](int k) {
        if (!o->quiet) std::cerr << "\rsimulate: frame " << k << std::flush;
      });
      if (!o->quiet) std::cerr << "\n";
      std::cout << "simulate: " << o->p.scenario << ", " << r.frames << " frames, seed " << o->p.seed << " -> "
                << o->p.out << " (" << r.bytes / 1024 << " KiB); render " << r.render_ms_mean << " ms/frame mean, "
                << r.render_ms_max << " ms max; total " << r.total_ms / 1000.0 << " s\n";
      if (!o->p.preview.empty()) std::cout << "simulate: preview " << o->p.preview << "\n";
      std::cout << "simulate: ok\n";
      return 0;
    };
  });
}

}  // namespace demoseg::tool
