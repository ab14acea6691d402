#include "demoseg/sim/simulate.hpp"

#include <chrono>
#include <filesystem>
#include <string>

#include "demoseg/core/error.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/io/png.hpp"
#include "demoseg/sim/designation.hpp"
#include "demoseg/sim/scenario.hpp"

namespace fs = std::filesystem;

namespace demoseg::sim {
namespace {

// Purposes of the run's independent random streams (Rng::stream).
enum Stream : std::uint64_t { kPlanStream = 1, kRobotStream = 2, kSensorStream = 3 };

const char* const kDatasetFiles[] = {"camera.json", "odometry.txt", "groundtruth.txt", "scene.json"};
const char* const kDatasetDirs[] = {"depth", "rgb", "labels"};

// Refuses to write over an existing dataset unless asked, and then removes only the dataset's own files, so
// that frames of an older, longer run cannot survive as a silent tail of the new one.
void prepareFolder(const SimulateParams& p) {
  std::error_code ec;
  if (!fs::exists(p.out, ec)) return;
  if (!fs::is_directory(p.out, ec)) throw IoError(p.out + ": exists and is not a folder");
  bool holds = false;
  for (const char* f : kDatasetFiles) holds = holds || fs::exists(fs::path(p.out) / f, ec);
  for (const char* d : kDatasetDirs) holds = holds || fs::exists(fs::path(p.out) / d, ec);
  if (!holds) return;
  if (!p.overwrite) throw IoError(p.out + ": already holds a dataset (pass --overwrite to replace it)");
  for (const char* f : kDatasetFiles) fs::remove(fs::path(p.out) / f, ec);
  for (const char* d : kDatasetDirs) fs::remove_all(fs::path(p.out) / d, ec);
  if (ec) throw IoError(p.out + ": cannot remove the old dataset (" + ec.message() + ")");
}

std::uint64_t folderBytes(const std::string& dir) {
  std::uint64_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) n += e.file_size();
  }
  return n;
}

}  // namespace

void SimulateParams::validate() const {
  const int defaults = defaultFrames(scenario);  // throws for an unknown scenario
  const int n = frames.value_or(defaults);
  if (n <= 0) throw ParameterError("frames must be > 0, got " + std::to_string(n));
  if (scenario == "volume-pair" && n != 2) {
    throw ParameterError("scenario 'volume-pair' is an intact/excavated pair: frames must be 2, got " + std::to_string(n));
  }
  if (n > 100000) throw ParameterError("frames must be <= 100000 (dataset numbering), got " + std::to_string(n));
  if (out.empty()) throw ParameterError("an output folder is required");
  kinect.validate();
  for (int f : preview_frames) {
    if (f < 0 || f >= n) {
      throw ParameterError("preview frame " + std::to_string(f) + " is outside 0.." + std::to_string(n - 1));
    }
  }
}

SimulateResult simulate(const SimulateParams& p, const std::function<void(int)>& progress) {
  p.validate();
  const auto t_start = std::chrono::steady_clock::now();
  const int n = p.frames.value_or(defaultFrames(p.scenario));
  prepareFolder(p);
  if (p.scenario == "designation") return simulateDesignation(p, progress);  // static robot, 30 Hz spot frames
  auto scenario = makeScenario(p.scenario, p.seed);
  Rng plan = Rng::stream(p.seed, kPlanStream);
  Robot robot(scenario->robotParams(), scenario->startPose(), Rng::stream(p.seed, kRobotStream));
  io::DatasetWriter writer(p.out, p.kinect.camera);

  SceneContext ctx;
  ctx.seed = p.seed;
  ctx.frames = n;
  ctx.kinect = p.kinect;
  ctx.robot = robot.params();
  std::vector<StepRecord> steps;
  SimulateResult result;
  double render_total = 0;
  for (int k = 0; k < n; ++k) {
    if (k == 0) {
      steps.push_back(StepRecord{});
    } else {
      // The arm works from where the robot stands, then the base relocates for the next snapshot.
      const Pose camera_before = robot.trueCamera();  // where frame k - 1 was taken
      StepRecord r = scenario->advance(k, robot.truth(), plan);
      r.cumulative_removed_volume_m3 = steps.back().cumulative_removed_volume_m3 + r.removed_volume_m3;
      const double dx = scenario->plannedMove(k, robot.odometry(), plan);
      if (dx != 0.0) robot.drive(dx);
      else robot.wait();
      const Pose camera_after = robot.trueCamera();
      const CameraIntrinsics& cam = p.kinect.camera;
      auto imaged = [&cam](const Pose& T_world_camera, const Eigen::Vector3d& world) {
        const Eigen::Vector3d q = T_world_camera.inverse() * world;
        if (q.z() <= 0.0) return false;
        const double u = cam.fx * q.x() / q.z() + cam.cx, v = cam.fy * q.y() / q.z() + cam.cy;
        return u >= -0.5 && v >= -0.5 && u < cam.width - 0.5 && v < cam.height - 0.5;
      };
      if (const auto seen = scenario->lastRemovedVolumeWhere([&](const Eigen::Vector3d& b, const Eigen::Vector3d& a) {
            return imaged(camera_before, b) && imaged(camera_after, a);
          })) {
        r.removed_volume_in_view_m3 = *seen;
      }
      steps.push_back(r);
    }
    ctx.true_base.push_back(robot.truth());
    ctx.odometry_base.push_back(robot.odometry());
    Rng sensor = Rng::stream(p.seed, kSensorStream, static_cast<std::uint64_t>(k));
    const auto t0 = std::chrono::steady_clock::now();
    const Pose truth = robot.trueCamera();
    const RenderedFrame f = renderKinect(scenario->scene(), truth, p.kinect, sensor);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    render_total += ms;
    result.render_ms_max = std::max(result.render_ms_max, ms);
    writer.writeFrame(robot.time(), f.depth, robot.odometryCamera(), &f.rgb, &f.labels, &truth);
    if (progress) progress(k);
  }
  writer.writeScene(scenario->sceneJson(ctx, steps));
  writer.finish();
  if (!p.preview.empty()) {
    std::vector<int> pf = p.preview_frames;
    if (pf.empty()) pf = n >= 3 ? std::vector<int>{0, n / 2, n - 1} : (n == 2 ? std::vector<int>{0, 1} : std::vector<int>{0});
    io::writePngRgb(p.preview, previewMosaic(p.out, pf));
  }
  result.frames = n;
  result.render_ms_mean = render_total / n;
  result.bytes = folderBytes(p.out);
  result.total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace demoseg::sim
