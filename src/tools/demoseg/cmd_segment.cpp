// `demoseg segment DATASET --variant V --json FILE --labels-out DIR` runs the propagator over a dataset;
// `demoseg segment --cloud FILE.pcd|ply --json FILE` segments one cloud with the first-frame logic.
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>
#include <pcl/point_types.h>

#include "commands.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/io/cloud_io.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/io/png.hpp"
#include "demoseg/segmentation/propagator.hpp"
#include "demoseg/segmentation/result_json.hpp"
#include "demoseg/segmentation/single_cloud.hpp"
#include "progress.hpp"
#include "segment_run.hpp"

namespace fs = std::filesystem;

namespace demoseg::tool {
namespace {

std::ofstream openOutput(const std::string& path) {
  if (!path.empty() && fs::path(path).has_parent_path()) {
    std::error_code ec;
    fs::create_directories(fs::path(path).parent_path(), ec);
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw OutputError(path + ": cannot create the output file");
  return out;
}

}  // namespace

int segmentStream(const SegmentOptions& o, const std::string& json_source, const std::string& source_name,
                  std::size_t expected, const NextFrame& next) {
  PropagatorParams params = variantParams(o.variant);
  params.setSeed(o.seed);
  Propagator prop(params);
  if (!o.labels_out.empty()) {
    std::error_code ec;
    fs::create_directories(o.labels_out, ec);
    if (ec) throw OutputError(o.labels_out + ": cannot create the labels folder (" + ec.message() + ")");
  }
  std::ofstream json;
  if (!o.json.empty()) json = openOutput(o.json);
  if (json) json << "{\"variant\":\"" << o.variant << "\"," << json_source << ",\"frames\":[\n";
  const auto closeJson = [&] {
    if (!json) return;
    json << "\n]}\n";
    json.close();
    if (!json) throw OutputError(o.json + ": write failed");
  };
  ProgressBar bar("segment " + o.variant, expected);
  std::size_t lost = 0, feedback = 0, n = 0;
  double total_ms = 0;
  try {
    FrameResult r;
    while (next(prop, r)) {
      lost += r.status == FrameStatus::Lost;
      feedback += r.status == FrameStatus::Feedback;
      total_ms += r.time_ms;
      if (json) json << (n ? ",\n" : "") << frameToJson(r);
      if (!o.labels_out.empty()) io::writePngGray8((fs::path(o.labels_out) / (io::frameName(o.first + n) + ".png")).string(), r.labels);
      ++n;
      bar.update(n, std::string(toString(r.status)));
    }
  } catch (...) {
    bar.done();
    closeJson();  // what was segmented before the failure stays a valid document
    std::cout << "segment: " << n << " frames of " << source_name << " before the error\n";
    throw;
  }
  bar.done();
  closeJson();
  std::cout << "segment: " << n << " frames of " << source_name << " with " << o.variant << ", " << lost << " lost, "
            << feedback << " with feedback, mean " << (n ? total_ms / n : 0.0) << " ms/frame\n";
  return 0;
}

namespace {

int runDataset(const SegmentOptions& o) {
  const auto ds = io::Dataset::open(o.dataset);
  if (o.first >= ds.size()) {
    throw ParameterError("--first " + std::to_string(o.first) + ": the dataset has " + std::to_string(ds.size()) + " frames");
  }
  const std::size_t avail = ds.size() - o.first;
  const std::size_t n = o.frames > 0 ? std::min<std::size_t>(avail, static_cast<std::size_t>(o.frames)) : avail;
  std::size_t k = 0;
  return segmentStream(o, "\"dataset\":" + nlohmann::json(o.dataset).dump(), o.dataset, n,
                       [&](Propagator& prop, FrameResult& r) {
                         if (k >= n) return false;
                         const auto frame = ds.frame<pcl::PointXYZ>(o.first + k++);
                         r = prop.process(*frame.cloud, ds.camera(), frame.odometry, frame.timestamp);
                         return true;
                       });
}

int runCloud(const SegmentOptions& o) {
  const auto cloud = io::loadCloud<pcl::PointXYZ>(o.cloud);
  PropagatorParams params = variantParams(o.variant);
  params.setSeed(o.seed);
  const SingleCloudResult r = segmentCloud(*cloud, params);
  if (!o.json.empty()) {
    auto json = openOutput(o.json);
    json << "{\"cloud\":" << nlohmann::json(o.cloud).dump() << ",\"organized\":" << (r.organized ? "true" : "false")
         << ",\"frames\":[" << frameToJson(r.frame) << "]}\n";
  }
  const auto& c = r.frame.plane.coeffs;
  std::size_t cylinders = 0;
  for (const auto& ob : r.frame.obstacles) cylinders += ob.type == Obstacle::Type::Cylinder;
  std::cout << "segment: " << o.cloud << ": plane " << c[0] << " " << c[1] << " " << c[2] << " " << c[3] << ", "
            << r.frame.counts.wall << " wall / " << r.frame.counts.obstacle << " obstacle points, "
            << r.frame.obstacles.size() << " obstacles (" << cylinders << " cylinders)\n";
  for (const auto& ob : r.frame.obstacles)
    if (ob.type == Obstacle::Type::Cylinder)
      std::cout << "  cylinder radius " << ob.cylinder.radius << " m, length " << ob.cylinder.length << " m, "
                << ob.points << " points\n";
  return 0;
}

}  // namespace

void addSegment(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("segment", "Segment a dataset (wall / obstacles / primitives) or one PCD/PLY cloud");
  auto o = std::make_shared<SegmentOptions>();
  auto* ds = cmd->add_option("dataset", o->dataset, "dataset folder (demoseg or TUM RGB-D layout)");
  auto* cl = cmd->add_option("--cloud", o->cloud, "segment one .pcd/.ply cloud with the first-frame logic");
  ds->excludes(cl);
  cmd->add_option("--variant", o->variant, "odom-refined, odom-naive, odom-naive-nofeedback or sac-ia")
      ->check(CLI::IsMember(variantNames()));
  cmd->add_option("--json", o->json, "write the per-frame results as JSON");
  cmd->add_option("--labels-out", o->labels_out, "write one labels PNG per frame (1 wall, 2 obstacle, 3 other, 0 none)");
  cmd->add_option("--frames", o->frames, "process only the first N frames")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", o->seed, "seed of every randomized stage");
  cmd->add_option("--first", o->first, "start at this frame (it becomes the first frame)");
  addKinectSegmentOptions(*cmd, *o);
  cmd->callback([&run, o] {
    run = [o] {
      if (o->kinect) return runKinectSegment(*o);
      if (o->dataset.empty() && o->cloud.empty()) throw ParameterError("give a DATASET folder, --cloud FILE or --kinect");
      return o->cloud.empty() ? runDataset(*o) : runCloud(*o);
    };
  });
}

}  // namespace demoseg::tool
