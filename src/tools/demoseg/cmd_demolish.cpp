// `demoseg demolish`: the closed-loop autonomous demolition in the simulator (issue 7, docs/autonomy.md): the
// youBot approaches the wall, aligns, surveys, and pushes bricks out sub-task by sub-task, verifying every
// push by change detection, until no valid contact point is left. With --designation the supervisor first
// designates the wall's walled-in tubes (and a no-go region) with the laser from beside the robot at the survey
// pose (issue 8, docs/hri.md): the primitives demoseg::hri forms enter the loop's world model.
#include <cstdio>
#include <fstream>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "demoseg/autonomy/demolition.hpp"
#include "demoseg/autonomy/designation.hpp"
#include "demoseg/autonomy/report.hpp"
#include "demoseg/autonomy/sim_robot.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/io/png.hpp"
#include <nlohmann/json.hpp>
#include "demolish_run.hpp"
#include "progress.hpp"

namespace demoseg::tool {
namespace {
nlohmann::json vec3(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

// The designation episode's outcome beside its ground truth (issue 8): way-points, every sequence with its
// status, the primitives in the model frame, and the designated tubes' axis errors.
void writeDesignationJson(const std::string& path, const autonomy::DesignationRun& d, const sim::DesignationEpisode& e,
                          const autonomy::DemolitionReport& rep, const autonomy::SimRobot& robot) {
  nlohmann::json j;
  j["frames"] = d.frames;
  j["spot_frames"] = d.spot_frames;
  j["cpu_ms"] = d.cpu_ms;
  j["coordinates"] = "model frame (the survey's camera)";
  nlohmann::json wps = nlohmann::json::array();
  for (const auto& w : d.waypoints) wps.push_back({{"index", w.index}, {"point", vec3(w.point)}, {"time", w.time_s}});
  j["waypoints"] = wps;
  nlohmann::json seqs = nlohmann::json::array();
  std::size_t tube = 0;
  for (const auto& s : d.sequences) {
    nlohmann::json q = {{"status", hri::toString(s.status)}, {"message", s.message}, {"time", s.time_s}};
    nlohmann::json ids = nlohmann::json::array();
    for (const auto& w : s.waypoints) ids.push_back(w.index);
    q["waypoints"] = ids;
    if (s.primitive) {
      nlohmann::json pts = nlohmann::json::array();
      for (const auto& p : s.primitive->points) pts.push_back(vec3(p));
      q["kind"] = hri::toString(s.primitive->kind);
      q[s.primitive->kind == hri::PrimitiveKind::WalledInTube ? "axis" : "vertices"] = pts;
      if (s.primitive->kind == hri::PrimitiveKind::WalledInTube) {
        q["radius"] = s.primitive->radius_m;
        q["depth"] = s.primitive->depth_m;
        q["true_axis_error_m"] = d.tube_axis_error_m.at(tube++);
      }
    }
    seqs.push_back(q);
  }
  j["sequences"] = seqs;
  j["rejected_by_loop"] = rep.designation_rejected;
  nlohmann::json truth = nlohmann::json::array();
  for (const auto& t : e.walledInTubes()) {
    nlohmann::json axis = nlohmann::json::array();
    for (const auto& a : t.axis) axis.push_back(vec3(a));
    truth.push_back({{"id", t.id}, {"axis_world", axis}, {"radius", t.radius_m}, {"bricks_in_front", t.bricks_in_front}});
  }
  j["true_walled_in_tubes"] = truth;
  j["walled_in_pushes"] = robot.walledInPushes();
  std::ofstream f(path);
  f << j.dump(1) << "\n";
  if (!f) throw OutputError(path + ": cannot write the designation log");
}
}  // namespace

void prepareRunFolder(const std::string& out) {
  std::filesystem::create_directories(out + "/steps");
  // A page serving this folder (demoseg serve) must not show an earlier run's steps as this one's, nor take
  // its summary.json for this run's end.
  for (const auto& e : std::filesystem::directory_iterator(out + "/steps")) {
    if (e.path().filename().string().rfind("step_", 0) == 0) std::filesystem::remove(e.path());
  }
  for (const char* name : {"summary.json", "log.json", "final.png", "final.pcd", "final.json", "designation.json"}) {
    std::filesystem::remove(out + "/" + name);
  }
}

DemolishRun runDemolition(autonomy::DemolitionLoop& loop, const autonomy::GroundTruth* truth,
                          const DemolishRunOptions& o) {
  // With ground truth the bar counts bricks; a real robot has only its own progress estimate.
  ProgressBar bar("demolish", truth ? std::size_t(truth->removableBricks()) : 100);
  loop.onStep(
      [&](const autonomy::StepLog& s) {
        if (o.step_views && !s.view.empty()) {
          char name[64];
          std::snprintf(name, sizeof name, "/steps/step_%03d.png", s.step);
          io::writePngRgb(o.out + name, s.view);
          std::snprintf(name, sizeof name, "step_%03d", s.step);
          autonomy::writeScene(o.out + "/steps", name, s.scene, &s, s.progress, s.true_progress);
        }
        if (!o.quiet) {
          char note[96];
          std::snprintf(note, sizeof note, "push %d, progress %.1f %%", s.step + 1, 100 * s.progress);
          bar.update(truth ? std::size_t(truth->demolishedBricks()) : std::size_t(100 * s.progress), note);
        }
      },
      o.step_views);
  DemolishRun r;
  r.rep = loop.run();
  bar.done();
  r.sum = autonomy::summarize(r.rep, truth);
  autonomy::writeRunFolder(o.out, r.rep, r.sum, o.title);
  return r;
}

int finishDemolition(const DemolishRun& r, const std::string& out) {
  const autonomy::DemolitionSummary& sum = r.sum;
  std::printf("demolish: %s (%s); %d pushes, %d/%d removable bricks demolished (%.1f %%), %d collisions, "
              "progress %.1f %% (true %.1f %%, max error %.2f pp), push area error max %.1f %%, step %.0f ms "
              "median -> %s\n",
              sum.status.c_str(), sum.message.c_str(), sum.steps, sum.demolished_bricks, sum.removable_bricks,
              100 * sum.demolished_fraction, sum.collisions, 100 * sum.progress, 100 * sum.true_progress,
              sum.progress_error_max_pp, sum.push_area_error_max_pct, sum.step_time_median_ms, out.c_str());
  if (r.rep.status == "error" && r.rep.device_error) throw DeviceError(r.rep.message);  // exit 6
  if (r.rep.status == "error") throw Error(r.rep.message);
  return r.rep.status == "done" ? 0 : 4;
}

#ifndef DEMOSEG_HAVE_YOUBOT_ROS
int demolishOverRos(const std::string&, std::uint64_t, const Eigen::Vector3d&, int, const DemolishRunOptions&) {
  throw ParameterError("--ros: this demoseg was built without demoseg::youbot (ROS 1 and Debian's gencpp: "
                       "scripts/install-deps.sh, then configure with -DDEMOSEG_WITH_YOUBOT=ON)");
}
#endif

void addDemolish(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("demolish", "Run the closed-loop autonomous demolition on the simulated youBot: "
                                             "approach, survey, plan, push, verify by change detection");
  struct Options {
    std::string scenario = "mockup", out;
    std::uint64_t seed = 1;
    double wall_width = 0, wall_height = 0;
    std::vector<double> brick;
    int tubes = -1, walled_in = -1, max_pushes = 0;
    double wide_view_margin = autonomy::DemolitionParams{}.wide_view_margin_px;
    double tilt_view_margin = autonomy::DemolitionParams{}.tilt_view_margin_px;
    bool free_base = false;
    bool no_tube_check = false;
    std::vector<double> approach_rolls = autonomy::DemolitionParams{}.approach_rolls_deg;
    double unchecked_along_margin = autonomy::DemolitionParams{}.unchecked_along_margin_m;
    // The youBot's Kinect v1 has its tilt motor: the robot as it comes. SimRobotParams{} stays a fixed mount
    // (the library's robot is the one its caller describes); --camera-tilt-max 0 is that mount.
    double camera_tilt_max = autonomy::kKinectV1TiltRangeDeg;
    double tool_offset = robot::ToolParams{}.offset_m;
    bool designation = false, tubes_only = false, no_step_views = false, quiet = false, ros = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--scenario", o->scenario, "scenario (mockup)")->capture_default_str();
  cmd->add_option("--seed", o->seed, "random seed (start pose, odometry, sensor noise, tube layout)")->capture_default_str();
  cmd->add_option("--out", o->out, "run folder to write (log.json, summary.json, report.md, PNGs)")->required();
  cmd->add_option("--wall-width", o->wall_width, "wall width, m (default: the paper's mock-up, 10 bricks a course)");
  cmd->add_option("--wall-height", o->wall_height, "wall height, m (default: 9 courses)");
  cmd->add_option("--brick-size", o->brick, "brick W,H,D in m (default 0.07,0.045,0.035)")->delimiter(',')->expected(3);
  cmd->add_option("--tubes", o->tubes, "number of tubes laid out from the seed (default: the mock-up's 4 fixed tubes)");
  cmd->add_option("--walled-in", o->walled_in,
                  "walled-in tubes hidden inside the bricks, laid out from the seed (default: 1 with --designation, "
                  "else 0); pushing a brick in front of one is a collision");
  cmd->add_flag("--designation", o->designation,
                "before demolishing, the supervisor designates the walled-in tubes and a no-go region with the laser "
                "(simulated, detected by demoseg::hri from the robot's camera at the survey pose)");
  cmd->add_flag("--tubes-only", o->tubes_only, "with --designation: designate the walled-in tubes, no no-go region");
  cmd->add_flag("--no-step-views", o->no_step_views, "skip the per-step augmented PNGs and 3D scenes (steps/step_NNN.{png,pcd,json})");
  cmd->add_flag("--quiet", o->quiet, "print only the summary line");
  cmd->add_flag("--free-base-pose", o->free_base,
                "take each registered base pose as registration gives it (6 DOF) instead of on the survey's floor "
                "(for a base that pitches, e.g. on rubble; docs/autonomy.md)");
  cmd->add_flag("--no-tube-check", o->no_tube_check,
                "take every registered pose as it is, without checking it on the fitted tubes (for comparison; "
                "docs/autonomy.md, \"Tube check\")");
  cmd->add_option("--approach-rolls", o->approach_rolls,
                  "the pusher's joint-5 rolls to try, deg, in order (0: the rod below the wrist; 167: above it, for the "
                  "top of a wall; 0 alone is the loop before session 22; docs/robot.md \"Reach\")")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--unchecked-along-margin", o->unchecked_along_margin,
                  "m: while the tube check has not confirmed the base's position along the wall, the tubes along the "
                  "wall count this much longer at each end (0: off; docs/autonomy.md)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.1));
  cmd->add_option("--wide-view-margin", o->wide_view_margin,
                  "measure a push from farther back when what it may take is not this many pixels inside the working view "
                  "(negative, the default: never; 4 is a good value, see docs/autonomy.md)")
      ->capture_default_str();
  cmd->add_option("--tilt-view-margin", o->tilt_view_margin,
                  "tilt the camera to measure a push when what it may take is not this many pixels inside the view, "
                  "and to look at contacts out of it (negative: never; docs/autonomy.md)")
      ->capture_default_str()
      ->check(CLI::Range(-1e9, 199.0));
  cmd->add_option("--camera-tilt-max", o->camera_tilt_max,
                  "the simulated Kinect's tilt motor range either way, deg (27, the default: a Kinect v1's motor, which the loop tilts only to measure and check what the working view does not see, e.g. the upper courses of a wall taller than the mock-up; 0: a fixed mount; docs/autonomy.md)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 45.0));
  cmd->add_option("--tool-offset", o->tool_offset,
                  "the pusher's bracket, m: the rod pushes this far below the wrist (0: a straight rod; docs/robot.md)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.3));
  cmd->add_option("--max-pushes", o->max_pushes,
                  "stop after this many pushes (status max_pushes, exit 4; default 0: three per brick of the surveyed wall)")
      ->check(CLI::NonNegativeNumber);
  auto* ros = cmd->add_flag("--ros", o->ros,
                            "run the loop over ROS 1 on the youBot driver's topics and a camera's organized cloud (a "
                            "real youBot, or demoseg_sim_youbot); the wall is what the camera sees (docs/ros.md)");
  for (const char* opt : {"--scenario", "--wall-width", "--wall-height", "--tubes", "--walled-in", "--designation",
                          "--tubes-only", "--camera-tilt-max"}) {
    ros->excludes(cmd->get_option(opt));
  }
  cmd->callback([&run, o] {
    run = [o] {
      if (o->ros) {
        const sim::MockupParams mock;  // the masonry unit, known to the crew
        Eigen::Vector3d brick(mock.brick_width_m, mock.brick_height_m, mock.brick_depth_m);
        if (!o->brick.empty()) brick = Eigen::Vector3d(o->brick[0], o->brick[1], o->brick[2]);
        return demolishOverRos(o->out, o->seed, brick, o->max_pushes,
                               {o->out, "ROS, seed " + std::to_string(o->seed), !o->no_step_views, o->quiet});
      }
      if (o->scenario != "mockup") {
        throw ParameterError("--scenario: the closed loop runs on \"mockup\" walls, not \"" + o->scenario + "\"");
      }
      if (o->tubes < -1) throw ParameterError("--tubes: must be >= 0");
      if (o->walled_in < -1) throw ParameterError("--walled-in: must be >= 0");
      const int walled_in = o->walled_in >= 0 ? o->walled_in : (o->designation ? 1 : 0);
      if (o->designation && walled_in == 0) {
        throw ParameterError("--designation: the wall has no walled-in tube to designate (--walled-in 0)");
      }
      std::optional<Eigen::Vector3d> brick_opt;
      if (!o->brick.empty()) brick_opt = Eigen::Vector3d(o->brick[0], o->brick[1], o->brick[2]);
      autonomy::SimRobotParams sp = autonomy::simWall(o->seed, o->wall_width, o->wall_height, o->tubes, walled_in,
                                                      brick_opt ? &*brick_opt : nullptr);
      sp.youbot.tool.offset_m = o->tool_offset;
      sp.camera_tilt_max_deg = o->camera_tilt_max;
      const Eigen::Vector3d brick(sp.wall.brick_width_m, sp.wall.brick_height_m, sp.wall.brick_depth_m);
      autonomy::SimRobot robot(sp);
      autonomy::DemolitionParams dp;
      dp.brick_size_m = brick;  // the masonry unit is known to the crew
      dp.seed = o->seed;
      dp.max_pushes = o->max_pushes;
      dp.wide_view_margin_px = o->wide_view_margin;
      dp.tilt_view_margin_px = o->tilt_view_margin;
      dp.base_on_floor = !o->free_base;
      dp.tube_check = !o->no_tube_check;
      dp.approach_rolls_deg = o->approach_rolls;
      dp.unchecked_along_margin_m = o->unchecked_along_margin;
      autonomy::DemolitionLoop loop(robot, dp, &robot);
      prepareRunFolder(o->out);
      std::optional<autonomy::DesignationRun> designation;
      std::optional<sim::DesignationEpisode> episode;
      if (o->designation) {
        loop.onSurvey([&](const autonomy::Snapshot&) {
          episode.emplace(robot.designationEpisode({}, !o->tubes_only));
          if (!o->quiet) std::printf("demolish: designation episode, %d frames at 30 Hz\n", episode->frames());
          designation = autonomy::runDesignation(*episode);
          loop.addDesignated(designation->designated);
        });
      }
      std::ostringstream title;
      title << o->scenario << ", seed " << o->seed;
      const DemolishRun r = runDemolition(loop, &robot, {o->out, title.str(), !o->no_step_views, o->quiet});
      const autonomy::DemolitionReport& rep = r.rep;
      if (designation) writeDesignationJson(o->out + "/designation.json", *designation, *episode, rep, robot);
      if (designation) {
        double worst = 0;
        for (double e : designation->tube_axis_error_m) worst = std::max(worst, e);
        std::printf("demolish: designated %zu tube segment(s) and %zu no-go region(s) from %zu way-points (tube axis "
                    "within %.1f mm of the truth); %d pushes in front of a walled-in tube\n",
                    rep.designated.tubes.size(), rep.designated.no_go.size(), designation->waypoints.size(),
                    1e3 * worst, robot.walledInPushes());
      } else if (sp.wall.walled_in_tubes > 0) {
        std::printf("demolish: %d walled-in tube(s), not designated: %d pushes in front of one\n",
                    sp.wall.walled_in_tubes, robot.walledInPushes());
      }
      return finishDemolition(r, o->out);
    };
  });
}

}  // namespace demoseg::tool
