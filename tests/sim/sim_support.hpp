#pragma once
// Helpers of the simulator tests: analytic scenes and the bundled dataset.
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include "demoseg/sim/geometry.hpp"
#include "demoseg/sim/kinect.hpp"
#include "demoseg/sim/simulate.hpp"
#include "test_support.hpp"

namespace demoseg::test {

/// A wall (a large box) whose front face is the plane z = z_m, seen from the origin.
inline sim::Scene flatWall(double z_m) {
  sim::Scene s;
  sim::Box b;
  b.min = Eigen::Vector3d(-20, -20, z_m);
  b.max = Eigen::Vector3d(20, 20, z_m + 0.2);
  b.label = kWall;
  b.id = 0;
  s.addBox(b);
  s.build();
  return s;
}

/// Unit ray of pixel (u, v) in the camera frame.
inline Eigen::Vector3d pixelRay(const CameraIntrinsics& c, int u, int v) {
  return Eigen::Vector3d((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0).normalized();
}

/// The dataset of data/mockup30's command, as bundled. The physics tests run on exactly what users get; the
/// checksum test proves it is what the code makes.
inline std::string bundledMockup() { return std::string(DEMOSEG_SOURCE_DIR) + "/data/mockup30"; }
inline bool haveBundledMockup() { return std::filesystem::exists(bundledMockup() + "/scene.json"); }

/// Simulates into a fresh temp folder (kept alive by the returned TempDir).
inline std::unique_ptr<TempDir> simulateInto(const std::string& scenario, int frames, std::uint64_t seed,
                                            const std::string& tag) {
  auto dir = std::make_unique<TempDir>(tag);
  sim::SimulateParams p;
  p.scenario = scenario;
  p.frames = frames;
  p.seed = seed;
  p.out = dir->str() + "/ds";
  sim::simulate(p);
  return dir;
}

}  // namespace demoseg::test
