// `demoseg progress DATASET --json FILE [--png FILE] [--poses SEGMENT.json] [--voxel M]`: the diff of every
// consecutive pair of a sequence and the task's progress (fraction of the initial wall demolished).
#include <iostream>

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
  std::string dataset, json, png, poses, hull = "both";
  double voxel_m = 0.01;
};

int runProgress(const Options& o) {
  change::DiffParams params;
  params.voxel_m = o.voxel_m;
  params.hull = change::parseHullMode(o.hull, "progress --hull");
  params.validate("progress");
  const auto ds = io::Dataset::open(o.dataset);
  const auto poses = o.poses.empty() ? change::datasetPoses(ds) : change::readSegmentPoses(o.poses);
  std::optional<Plane> plane0 = poses.plane_k.empty() ? std::nullopt : poses.plane_k[0];
  std::string plane_source = o.poses.empty() ? "scene.json" : "segment json";
  if (!plane0) {
    const auto truth = change::datasetPoses(ds);
    if (truth.plane_k[0]) plane0 = truth.plane_k[0], plane_source = "scene.json";
  }
  if (!plane0) plane0 = change::fitWallPlane(ds.frame<pcl::PointXYZ>(0).cloud), plane_source = "ransac";
  const auto rep = change::runSequence(ds, poses, *plane0, params);

  nlohmann::json steps = nlohmann::json::array();
  for (const auto& s : rep.steps) {
    nlohmann::json e = changeJson(s.diff);
    e["index"] = s.after;
    e["before"] = s.before;
    e["after"] = s.after;
    e["fraction"] = s.progress.fraction;
    e["cumulative_area_m2"] = s.progress.cumulative_area_m2;
    e["cumulative_fraction"] = s.progress.cumulative_fraction;
    steps.push_back(e);
  }
  nlohmann::json j = {{"dataset", o.dataset},
                      {"poses", rep.poses_source},
                      {"plane_source", plane_source},
                      {"voxel_m", params.voxel_m},
                      {"initial_wall_area_m2", rep.initial_wall_area_m2},
                      {"steps", steps},
                      {"time_ms", rep.time_ms}};
  writeJson(o.json, j);
  if (!o.png.empty()) io::writePngRgb(o.png, rep.front_view);
  const double last = rep.steps.empty() ? 0.0 : rep.steps.back().progress.cumulative_fraction;
  std::cout << "progress: " << rep.steps.size() << " steps, initial wall " << rep.initial_wall_area_m2 << " m^2, "
            << last * 100 << " % demolished; poses: " << rep.poses_source << "; plane: " << plane_source << "\n";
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
  cmd->add_option("--voxel", o->voxel_m, "octree leaf size in metres (default 0.01)");
  cmd->add_option("--hull", o->hull, "convex|concave|both|none (default both)");
  cmd->callback([&run, o] { run = [o] { return runProgress(*o); }; });
}

}  // namespace demoseg::tool
