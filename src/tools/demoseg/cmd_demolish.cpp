// `demoseg demolish`: the closed-loop autonomous demolition in the simulator (issue 7, docs/autonomy.md): the
// youBot approaches the wall, aligns, surveys, and pushes bricks out sub-task by sub-task, verifying every
// push by change detection, until no valid contact point is left.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "demoseg/autonomy/demolition.hpp"
#include "demoseg/autonomy/report.hpp"
#include "demoseg/autonomy/sim_robot.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/io/png.hpp"
#include "progress.hpp"

namespace demoseg::tool {

void addDemolish(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("demolish", "Run the closed-loop autonomous demolition on the simulated youBot: "
                                             "approach, survey, plan, push, verify by change detection");
  struct Options {
    std::string scenario = "mockup", out;
    std::uint64_t seed = 1;
    double wall_width = 0, wall_height = 0;
    std::vector<double> brick;
    int tubes = -1;
    bool no_step_views = false, quiet = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--scenario", o->scenario, "scenario (mockup)")->capture_default_str();
  cmd->add_option("--seed", o->seed, "random seed (start pose, odometry, sensor noise, tube layout)")->capture_default_str();
  cmd->add_option("--out", o->out, "run folder to write (log.json, summary.json, report.md, PNGs)")->required();
  cmd->add_option("--wall-width", o->wall_width, "wall width, m (default: the paper's mock-up, 10 bricks a course)");
  cmd->add_option("--wall-height", o->wall_height, "wall height, m (default: 9 courses)");
  cmd->add_option("--brick-size", o->brick, "brick W,H,D in m (default 0.07,0.045,0.035)")->delimiter(',')->expected(3);
  cmd->add_option("--tubes", o->tubes, "number of tubes laid out from the seed (default: the mock-up's 4 fixed tubes)");
  cmd->add_flag("--no-step-views", o->no_step_views, "skip the per-step augmented PNGs");
  cmd->add_flag("--quiet", o->quiet, "print only the summary line");
  cmd->callback([&run, o] {
    run = [o] {
      if (o->scenario != "mockup") {
        throw ParameterError("--scenario: the closed loop runs on \"mockup\" walls, not \"" + o->scenario + "\"");
      }
      autonomy::SimRobotParams sp;
      sp.seed = o->seed;
      if (o->tubes < -1) throw ParameterError("--tubes: must be >= 0");
      sp.wall.tube_count = o->tubes;
      Eigen::Vector3d brick(sp.wall.brick_width_m, sp.wall.brick_height_m, sp.wall.brick_depth_m);
      if (!o->brick.empty()) brick = Eigen::Vector3d(o->brick[0], o->brick[1], o->brick[2]);
      if (o->wall_width > 0 || o->wall_height > 0 || !o->brick.empty()) {
        const double w = o->wall_width > 0 ? o->wall_width : sp.wall.bricks_per_course * sp.wall.brick_width_m;
        const double h = o->wall_height > 0 ? o->wall_height : sp.wall.courses * sp.wall.brick_height_m;
        sp.wall.setWall(w, h, brick);
      }
      autonomy::SimRobot robot(sp);
      autonomy::DemolitionParams dp;
      dp.brick_size_m = brick;  // the masonry unit is known to the crew
      dp.seed = o->seed;
      autonomy::DemolitionLoop loop(robot, dp, &robot);
      std::filesystem::create_directories(o->out + "/steps");
      ProgressBar bar("demolish", std::size_t(robot.removableBricks()));
      loop.onStep(
          [&](const autonomy::StepLog& s) {
            if (!o->no_step_views && !s.view.empty()) {
              char name[64];
              std::snprintf(name, sizeof name, "/steps/step_%03d.png", s.step);
              io::writePngRgb(o->out + name, s.view);
            }
            if (!o->quiet) {
              char note[96];
              std::snprintf(note, sizeof note, "push %d, progress %.1f %%", s.step + 1, 100 * s.progress);
              bar.update(std::size_t(robot.demolishedBricks()), note);
            }
          },
          !o->no_step_views);
      const autonomy::DemolitionReport rep = loop.run();
      bar.done();
      const autonomy::DemolitionSummary sum = autonomy::summarize(rep, &robot);
      std::ostringstream title;
      title << o->scenario << ", seed " << o->seed;
      autonomy::writeRunFolder(o->out, rep, sum, title.str());
      std::printf("demolish: %s (%s); %d pushes, %d/%d removable bricks demolished (%.1f %%), %d collisions, "
                  "progress %.1f %% (true %.1f %%, max error %.2f pp), push area error max %.1f %%, step %.0f ms "
                  "median -> %s\n",
                  sum.status.c_str(), sum.message.c_str(), sum.steps, sum.demolished_bricks, sum.removable_bricks,
                  100 * sum.demolished_fraction, sum.collisions, 100 * sum.progress, 100 * sum.true_progress,
                  sum.progress_error_max_pp, sum.push_area_error_max_pct, sum.step_time_median_ms, o->out.c_str());
      if (rep.status == "error") throw Error(rep.message);
      return rep.status == "done" ? 0 : 4;
    };
  });
}

}  // namespace demoseg::tool
