// `demoseg diff BEFORE AFTER --json FILE [--png FILE] [--voxel M] [--hull convex|concave|both]`: what one
// demolition move removed (issue 5; docs/change.md). BEFORE/AFTER are DATASET:INDEX or PCD/PLY files.
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>
#include <pcl/point_types.h>

#include "change_json.hpp"
#include "commands.hpp"
#include "demoseg/change/impl/diff.hpp"
#include "demoseg/change/sequence.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/io/cloud_io.hpp"
#include "demoseg/io/png.hpp"

namespace demoseg::tool {
namespace {

struct Source {
  bool dataset = false;
  std::string folder, file;
  std::size_t index = 0;
};

// "DATASET:INDEX" when the part before the last ':' is a folder and the rest a number; a file otherwise.
Source parseSource(const std::string& arg) {
  Source s;
  const auto colon = arg.rfind(':');
  if (colon != std::string::npos && std::filesystem::is_directory(arg.substr(0, colon))) {
    const std::string idx = arg.substr(colon + 1);
    if (idx.empty() || idx.find_first_not_of("0123456789") != std::string::npos)
      throw ParameterError("diff: '" + arg + "': the frame index after ':' must be a non-negative integer");
    s.dataset = true;
    s.folder = arg.substr(0, colon);
    s.index = std::stoul(idx);
    return s;
  }
  if (std::filesystem::is_directory(arg))
    throw ParameterError("diff: '" + arg + "' is a dataset folder; name a frame as " + arg + ":INDEX");
  s.file = arg;
  return s;
}

struct Options {
  std::string before, after, json, png, poses, hull = "both";
  double voxel_m = 0.01;
  std::optional<double> alpha_m2;
  bool aligned = false;
};

int runDiff(const Options& o) {
  change::DiffParams params;
  params.voxel_m = o.voxel_m;
  params.hull = change::parseHullMode(o.hull, "diff --hull");
  params.alpha_m2 = o.alpha_m2;
  const change::ChangeDetector detector(params);  // validates before any file is read

  const Source b = parseSource(o.before), a = parseSource(o.after);
  change::DiffInput<pcl::PointXYZ> in;
  std::string poses_source = "identity (--aligned)";
  std::optional<Plane> plane;
  if (b.dataset && a.dataset) {
    if (b.folder != a.folder && !o.aligned)
      throw ParameterError("diff: BEFORE and AFTER are frames of two datasets (" + b.folder + ", " + a.folder +
                           "), whose poses are not related; pass --aligned if they share one frame");
    const auto ds = io::Dataset::open(b.folder);
    in.before = ds.frame<pcl::PointXYZ>(b.index).cloud;
    in.after = (a.folder == b.folder ? ds : io::Dataset::open(a.folder)).frame<pcl::PointXYZ>(a.index).cloud;
    if (!o.aligned) {
      const auto poses = o.poses.empty() ? change::datasetPoses(ds) : change::readSegmentPoses(o.poses);
      const std::size_t need = std::max(b.index, a.index);
      if (poses.T_0_k.size() <= need)
        throw DataError("diff: poses (" + poses.source + ") have no frame " + std::to_string(need));
      in.T_before_after = poses.T_0_k[b.index].inverse() * poses.T_0_k[a.index];
      poses_source = poses.source;
      if (poses.plane_k[b.index]) plane = poses.plane_k[b.index];
      else if (!o.poses.empty()) {
        const auto truth = change::datasetPoses(ds);
        if (truth.plane_k[b.index]) plane = truth.plane_k[b.index];
      }
    }
  } else {
    if (!o.aligned)
      throw ParameterError("diff: BEFORE and AFTER are point-cloud files with no transform between them; their "
                           "frames may differ. Pass --aligned if they are already in one frame, or give dataset "
                           "frames (DATASET:INDEX) whose poses are known");
    in.before = b.dataset ? io::Dataset::open(b.folder).frame<pcl::PointXYZ>(b.index).cloud : io::loadCloud<pcl::PointXYZ>(b.file);
    in.after = a.dataset ? io::Dataset::open(a.folder).frame<pcl::PointXYZ>(a.index).cloud : io::loadCloud<pcl::PointXYZ>(a.file);
  }
  std::string plane_source = plane ? (poses_source.rfind("segment", 0) == 0 && !o.poses.empty() ? "segment json" : "scene.json")
                                   : "ransac";
  if (!plane) {
    if (!in.before) throw DataError("diff: the before cloud is null");
    plane = change::fitWallPlane(in.before);
  }
  in.plane = *plane;
  const auto r = detector.run(in);

  nlohmann::json j = changeJson(r);
  j["before"] = o.before;
  j["after"] = o.after;
  j["poses"] = poses_source;
  j["plane_source"] = plane_source;
  j["plane"] = {plane->coeffs[0], plane->coeffs[1], plane->coeffs[2], plane->coeffs[3]};
  j["voxel_m"] = params.voxel_m;
  j["hull"] = change::toString(params.hull);
  writeJson(o.json, j);
  if (!o.png.empty()) {
    change::ProgressParams pp;
    pp.cell_m = params.voxel_m;
    change::ProgressTracker map(*plane, pp);
    map.setInitial(change::toScan<pcl::PointXYZ>(in.before, Pose::Identity(), "diff: before cloud"));
    map.addStep(r, Pose::Identity());
    io::writePngRgb(o.png, map.frontView());
  }
  std::cout << "diff: " << change::toString(r.status) << ", area " << r.area_m2 * 1e4 << " cm^2 in " << r.regions.size()
            << " region(s), volume convex " << r.volume_convex_m3 * 1e6 << " concave " << r.volume_concave_m3 * 1e6
            << " 2.5D " << r.volume_25d_m3 * 1e6 << " cm^3, " << r.changed_voxels << " changed voxels, " << r.time_ms
            << " ms; poses: " << poses_source << "; plane: " << plane_source << "\n";
  return 0;
}

}  // namespace

void addDiff(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("diff", "What a move demolished between two frames: area, regions, volumes (JSON, PNG)");
  auto o = std::make_shared<Options>();
  cmd->add_option("before", o->before, "DATASET:INDEX or a .pcd/.ply file")->required();
  cmd->add_option("after", o->after, "DATASET:INDEX or a .pcd/.ply file")->required();
  cmd->add_option("--json", o->json, "write the result as JSON to FILE")->required();
  cmd->add_option("--png", o->png, "write the front-view map (intact grey, demolished red, obstacles green)");
  cmd->add_option("--voxel", o->voxel_m, "octree leaf size in metres (default 0.01)");
  cmd->add_option("--hull", o->hull, "convex|concave|both|none (default both)");
  cmd->add_option("--alpha", o->alpha_m2, "alpha of the concave hull in m^2 (default automatic)");
  cmd->add_option("--poses", o->poses, "JSON of `demoseg segment --json` giving the frames' poses and planes");
  cmd->add_flag("--aligned", o->aligned, "the two inputs are already in one frame (identity transform)");
  cmd->callback([&run, o] { run = [o] { return runDiff(*o); }; });
}

}  // namespace demoseg::tool
