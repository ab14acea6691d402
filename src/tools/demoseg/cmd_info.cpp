// `demoseg info [PATH]`: what this build of demoseg is and can do, and a summary of a dataset folder or a
// point-cloud file, so a user can check their data loads before running anything long.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>

#include <pcl/point_types.h>

#include "commands.hpp"
#include "demoseg/io/cloud_io.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/version.hpp"

namespace demoseg::tool {
namespace {

void describeDataset(const std::string& path) {
  const auto ds = io::Dataset::open(path);
  const auto& c = ds.camera();
  std::cout << "dataset " << path << " (" << (ds.format() == io::Dataset::Format::TumRgbd ? "TUM RGB-D" : "demoseg")
            << ")\n  frames: " << ds.size() << "\n  camera: " << c.width << "x" << c.height << " fx " << c.fx
            << " fy " << c.fy << " cx " << c.cx << " cy " << c.cy << " depth_scale " << c.depth_scale
            << "\n  odometry: " << (ds.hasOdometry() ? "yes" : "no (identity)")
            << "\n  ground truth: poses " << (ds.hasGroundTruth() ? "yes" : "no") << ", labels "
            << (ds.hasLabels() ? "yes" : "no") << ", scene.json " << (ds.scene() ? "yes" : "no") << "\n";
  const auto f = ds.frame<pcl::PointXYZ>(0);
  std::size_t valid = 0;
  float zmin = std::numeric_limits<float>::infinity(), zmax = 0;
  for (const auto& p : *f.cloud) {
    if (!std::isfinite(p.z)) continue;
    ++valid;
    zmin = std::min(zmin, p.z);
    zmax = std::max(zmax, p.z);
  }
  std::cout << "  frame 0: " << valid << " valid points of " << f.cloud->size();
  if (valid) std::cout << ", depth " << zmin << " .. " << zmax << " m";
  std::cout << "\n";
}

void describeCloud(const std::string& path) {
  const auto cloud = io::loadCloud<pcl::PointXYZ>(path);
  std::size_t valid = 0;
  for (const auto& p : *cloud) valid += std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  std::cout << "cloud " << path << ": " << cloud->width << "x" << cloud->height << " ("
            << (cloud->isOrganized() ? "organized" : "unorganized") << "), " << valid << " finite points\n";
}

}  // namespace

void addInfo(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("info", "Describe this build, and summarize a dataset folder or a PCD/PLY file");
  auto path = std::make_shared<std::string>();
  cmd->add_option("path", *path, "dataset folder, or a .pcd/.ply file");
  cmd->callback([&run, path] {
    run = [path] {
      std::cout << "demoseg " << version_string() << "\n"
                << "  library: demoseg::core (core, io)\n"
                << "  inputs: demoseg dataset folders, TUM RGB-D sequences, PCD (ascii/binary/compressed), PLY\n";
      if (!path->empty()) {
        if (std::filesystem::is_directory(*path)) describeDataset(*path);
        else describeCloud(*path);
      }
      std::cout << "info: ok\n";
      return 0;
    };
  });
}

}  // namespace demoseg::tool
