// `demoseg progress DATASET --json FILE [--png FILE] [--poses SEGMENT.json] [--voxel M]`: the diff of every
// consecutive pair of a sequence and the task's progress (fraction of the initial wall demolished).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>

#include <nlohmann/json.hpp>
#include <pcl/point_types.h>

#include "change_json.hpp"
#include "commands.hpp"
#include "demoseg/change/sequence.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/io/png.hpp"

namespace demoseg::tool {
namespace {

struct Options {
  std::string dataset, json, png, poses, estimate, hull = "both";
  double voxel_m = 0.01;
};

int runProgress(const Options& o) {
  change::DiffParams params;
  params.voxel_m = o.voxel_m;
  params.hull = change::parseHullMode(o.hull, "progress --hull");
  params.validate("progress");
  const auto ds = io::Dataset::open(o.dataset);
  if (!o.poses.empty() && !o.estimate.empty())
    throw ParameterError("progress: --poses and --estimate both give the poses; pass one of them");
  const bool estimated = !o.poses.empty() || !o.estimate.empty();
  const auto poses = !o.poses.empty()      ? change::readSegmentPoses(o.poses)
                     : !o.estimate.empty() ? change::propagatedPoses(ds, o.estimate)
                                           : change::datasetPoses(ds);
  std::optional<Plane> plane0 = poses.plane_k.empty() ? std::nullopt : poses.plane_k[0];
  std::string plane_source = !estimated ? "scene.json" : !o.poses.empty() ? "segment json" : "propagator";
  if (!plane0) {
    const auto truth = change::datasetPoses(ds);
    if (truth.plane_k[0]) plane0 = truth.plane_k[0], plane_source = "scene.json";
  }
  if (!plane0) plane0 = change::fitWallPlane(ds.frame<pcl::PointXYZ>(0).cloud), plane_source = "ransac";
  const auto rep = change::runSequence(ds, poses, *plane0, params);
  // With estimated poses and a simulated dataset: the 2.5D volume with the true poses (and the true plane)
  // beside each method's estimated-pose volume, and every error against the simulator's removed volume.
  std::optional<change::SequenceReport> truth_rep;
  if (estimated && ds.hasGroundTruth()) {
    const auto truth = change::datasetPoses(ds);
    change::DiffParams tp = params;
    tp.hull = change::HullMode::None;
    truth_rep = change::runSequence(ds, truth, truth.plane_k[0] ? *truth.plane_k[0] : *plane0, tp);
  }
  std::map<std::string, std::vector<double>> errors;  // method -> signed relative errors over the steps
  // Removed volumes are what the excavation scenarios measure; a mock-up's pushed-out bricks open holes onto
  // the room, which no volume method here measures (the new surface lies beyond max_depth_m).
  bool volume_truth = false;
  if (ds.scene()) {
    const auto sj = nlohmann::json::parse(ds.scene()->json, nullptr, false);
    const std::string scenario = !sj.is_discarded() && sj.contains("scenario") && sj["scenario"].is_string() ? sj["scenario"].get<std::string>() : "";
    volume_truth = scenario == "excavation" || scenario == "volume-pair";
  }

  nlohmann::json steps = nlohmann::json::array();
  for (const auto& s : rep.steps) {
    nlohmann::json e = changeJson(s.diff);
    e["index"] = s.after;
    e["before"] = s.before;
    e["after"] = s.after;
    e["fraction"] = s.progress.fraction;
    e["cumulative_area_m2"] = s.progress.cumulative_area_m2;
    e["cumulative_fraction"] = s.progress.cumulative_fraction;
    std::optional<double> v25_true;
    for (const auto& ts : truth_rep ? truth_rep->steps : std::vector<change::SequenceStep>{})
      if (ts.after == s.after) v25_true = ts.diff.volume_25d_m3;
    if (v25_true) e["volume_25d_true_pose_m3"] = *v25_true;
    // Errors are against the volume dug where both frames look when the simulator recorded it (no diff can
    // see the rest), else against the whole step's volume; true_removed_volume_m3 is always the whole step.
    const auto whole = volume_truth ? change::trueRemovedVolume(ds, s.before, s.after) : std::nullopt;
    const auto in_view = volume_truth ? change::trueRemovedVolumeInView(ds, s.before, s.after) : std::nullopt;
    if (whole) e["true_removed_volume_m3"] = *whole;
    if (in_view) e["true_removed_volume_in_view_m3"] = *in_view;
    if (const auto removed = in_view ? in_view : whole; removed && *removed > 0) {
      e["volume_error_truth"] = in_view ? "in_view" : "whole_step";
      nlohmann::json err = nlohmann::json::object();
      auto add = [&](const std::string& name, double v) {
        err[name] = v / *removed - 1.0;
        errors[name].push_back(v / *removed - 1.0);
      };
      const std::string tag = estimated ? "_estimated_pose" : "";
      if (params.hull == change::HullMode::Convex || params.hull == change::HullMode::Both) add("convex" + tag, s.diff.volume_convex_m3);
      if (params.hull == change::HullMode::Concave || params.hull == change::HullMode::Both) add("concave" + tag, s.diff.volume_concave_m3);
      add("25d" + tag, s.diff.volume_25d_m3);
      if (v25_true) add("25d_true_pose", *v25_true);
      e["volume_error"] = err;
    }
    steps.push_back(e);
  }
  // Median |error| and the worst (signed) error of each method over the steps with a removed volume.
  nlohmann::json summary = nlohmann::json::object();
  for (auto& [name, v] : errors) {
    std::vector<double> a;
    for (double x : v) a.push_back(std::abs(x));
    std::sort(a.begin(), a.end());
    const double worst = *std::max_element(v.begin(), v.end(), [](double x, double y) { return std::abs(x) < std::abs(y); });
    const double med = a.size() % 2 ? a[a.size() / 2] : 0.5 * (a[a.size() / 2 - 1] + a[a.size() / 2]);
    summary[name] = {{"median_abs", med}, {"worst", worst}, {"steps", v.size()}};
  }
  nlohmann::json j = {{"dataset", o.dataset},
                      {"poses", rep.poses_source},
                      {"plane_source", plane_source},
                      {"voxel_m", params.voxel_m},
                      {"initial_wall_area_m2", rep.initial_wall_area_m2},
                      {"steps", steps},
                      {"volume_error_summary", summary},
                      {"time_ms", rep.time_ms}};
  writeJson(o.json, j);
  if (!o.png.empty()) io::writePngRgb(o.png, rep.front_view);
  const double last = rep.steps.empty() ? 0.0 : rep.steps.back().progress.cumulative_fraction;
  std::cout << "progress: " << rep.steps.size() << " steps, initial wall " << rep.initial_wall_area_m2 << " m^2, "
            << last * 100 << " % demolished; poses: " << rep.poses_source << "; plane: " << plane_source << "\n";
  if (!summary.empty()) {
    std::cout << "volume error against the simulator (median |error| / worst, " << errors.begin()->second.size() << " steps):";
    for (const auto& [name, v] : summary.items())
      std::cout << " " << name << " " << 100 * v["median_abs"].get<double>() << " % / " << 100 * v["worst"].get<double>() << " %;";
    std::cout << "\n";
  }
  return 0;
}

}  // namespace

void addProgress(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("progress", "Demolished area and volume of every step of a sequence, and the task's progress");
  auto o = std::make_shared<Options>();
  cmd->add_option("dataset", o->dataset, "dataset folder")->required();
  cmd->add_option("--json", o->json, "write the per-step figures as JSON to FILE")->required();
  cmd->add_option("--png", o->png, "write the cumulative front-view map");
  cmd->add_option("--poses", o->poses, "JSON of `demoseg segment --json` giving the frames' poses and planes");
  cmd->add_option("--estimate", o->estimate,
                  "estimate the poses with the propagator variant V (e.g. odom-refined), as `demoseg segment` does");
  cmd->add_option("--voxel", o->voxel_m, "octree leaf size in metres (default 0.01)");
  cmd->add_option("--hull", o->hull, "convex|concave|both|none (default both)");
  cmd->callback([&run, o] { run = [o] { return runProgress(*o); }; });
}

}  // namespace demoseg::tool
