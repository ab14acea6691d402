// The Kinect commands (issue 9): `demoseg record --kinect`, `demoseg segment --kinect` (the frame loop is
// segment's own, segment_run.hpp) and `demoseg export-fakenect`. Built with DEMOSEG_WITH_KINECT only
// (cmd_kinect_off.cpp otherwise).
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>
#include <pcl/point_types.h>

#include "commands.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/io/trajectory.hpp"
#include "demoseg/kinect/calibration.hpp"
#include "demoseg/kinect/fakenect.hpp"
#include "demoseg/kinect/grabber.hpp"
#include "progress.hpp"
#include "segment_run.hpp"

namespace fs = std::filesystem;

namespace demoseg::tool {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void onSignal(int) { g_interrupted = 1; }

/// Ctrl-C (or SIGTERM) ends a live run after the current frame, as a clean stop.
struct StopOnSignal {
  StopOnSignal() {
    g_interrupted = 0;
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
  }
  ~StopOnSignal() {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
  }
};

struct LiveOptions {
  std::string odometry, camera;
  double timeout_s = 2.0;
  std::size_t queue = 2;
  int frames = 0;
};

/// The caller's calibration (--camera), read before the device is opened so that a bad file is reported first.
std::optional<kinect::KinectCalibration> callerCalibration(const std::string& camera_json) {
  if (camera_json.empty()) return std::nullopt;
  auto calib = kinect::KinectCalibration::withDepthCamera(io::readCameraJson(camera_json));
  calib.validate();
  return calib;
}

/// Precedence (docs/kinect.md): the caller's calibration > the device's factory registration > the documented
/// defaults. Says once, on stderr (stdout may carry the JSON), which one is used.
kinect::KinectCalibration calibrationFor(const std::optional<kinect::KinectCalibration>& caller,
                                         const kinect::Grabber& grabber, const std::string& camera_json) {
  std::cerr << "kinect: " << grabber.registrationInfo() << "\n";
  if (!caller) return grabber.calibration();
  std::cerr << "kinect: calibration from " << camera_json << " (the caller's, used in place of "
            << (grabber.deviceRegistration() ? "the device registration" : "the defaults") << ")\n";
  return *caller;
}

/// The odometry prior of frame k: line k of --odometry, or the identity.
class OdometrySource {
 public:
  explicit OdometrySource(const std::string& path) : path_(path) {
    if (!path.empty()) poses_ = io::readTumTrajectory(path);
  }
  void require(std::size_t frames) const {
    if (!path_.empty() && frames > poses_.size())
      throw IoError(path_ + ": " + std::to_string(poses_.size()) + " poses for " + std::to_string(frames) +
                    " frames (one line per frame is required)");
  }
  Pose at(std::size_t k) const {
    if (path_.empty()) return Pose::Identity();
    require(k + 1);
    return poses_[k].pose;
  }

 private:
  std::string path_;
  std::vector<io::StampedPose> poses_;
};

std::string statsLine(const kinect::GrabberStats& s) {
  return std::to_string(s.delivered) + " frames from the Kinect, " + std::to_string(s.dropped()) + " dropped (" +
         std::to_string(s.dropped_device) + " by the device, " + std::to_string(s.dropped_queue) +
         " because processing fell behind), " + std::to_string(s.stalls) + " stall" + (s.stalls == 1 ? "" : "s");
}

/// The next frame of the grabber; nullopt at a requested end (frame count reached, Ctrl-C). A stall or a
/// device failure throws DeviceError after the grabber stopped.
std::optional<kinect::KinectFrame> nextFrame(kinect::Grabber& g, std::size_t done, int frames) {
  if ((frames > 0 && done >= static_cast<std::size_t>(frames)) || g_interrupted) return std::nullopt;
  kinect::ReadResult r = g.read();
  if (r.status == kinect::ReadStatus::Frame) return std::move(r.frame);
  if (r.status == kinect::ReadStatus::Stopped) return std::nullopt;
  g.stop();
  throw kinect::DeviceError(r.message);
}

kinect::GrabberParams grabberParams(const LiveOptions& o) {
  if (!(o.timeout_s > 0)) throw ParameterError("--timeout must be > 0 s");
  // Under fakenect (FAKENECT_PATH set), the recording is validated first: fakenect itself exit()s on a file it
  // cannot read, reads past a short frame and sleeps through damaged times (fakenect.hpp, docs/kinect.md).
  if (const char* rec = std::getenv("FAKENECT_PATH"); rec && *rec) kinect::checkFakenectRecording(rec);
  kinect::GrabberParams p;
  p.timeout_s = o.timeout_s;
  p.queue = o.queue;
  return p;
}

struct RecordOptions {
  LiveOptions live;
  bool kinect = false, overwrite = false;
  std::string out;
};

int runRecord(const RecordOptions& o) {
  if (!o.kinect) throw ParameterError("record needs a source: --kinect (the only one so far)");
  const auto caller = callerCalibration(o.live.camera);
  const OdometrySource odom(o.live.odometry);
  if (o.live.frames > 0) odom.require(static_cast<std::size_t>(o.live.frames));
  if (fs::exists(fs::path(o.out) / "camera.json") && !o.overwrite)
    throw OutputError(o.out + ": already holds a dataset (pass --overwrite to replace it)");
  if (o.overwrite) {  // the writer does not delete frames of an older, longer recording
    std::error_code ec;
    for (const char* sub : {"depth", "rgb", "labels"}) fs::remove_all(fs::path(o.out) / sub, ec);
  }
  StopOnSignal signals;
  kinect::Grabber grabber(grabberParams(o.live));
  const auto calib = calibrationFor(caller, grabber, o.live.camera);
  io::DatasetWriter writer(o.out, calib.depth);
  ProgressBar bar("record", static_cast<std::size_t>(std::max(o.live.frames, 0)));
  std::size_t n = 0;
  try {
    while (auto f = nextFrame(grabber, n, o.live.frames)) {
      const DepthImage depth = kinect::toDepthImage(f->raw, calib);
      const RgbImage rgb = kinect::registeredRgb(f->raw, calib);
      writer.writeFrame(f->timestamp, depth, odom.at(n), &rgb);
      bar.update(++n);
    }
  } catch (...) {
    bar.done();
    writer.finish();  // the frames recorded so far are a valid dataset
    std::cout << "record: " << n << " frames written to " << o.out << " before the error; "
              << statsLine(grabber.stats()) << "\n";
    throw;
  }
  grabber.stop();
  bar.done();
  writer.finish();
  std::cout << "record: " << n << " frames written to " << o.out << "; " << statsLine(grabber.stats()) << "\n";
  return 0;
}

struct ExportOptions {
  std::string dataset, out;
  double fps = 30.0;
  bool overwrite = false;
};

int runExport(const ExportOptions& o) {
  const auto ds = io::Dataset::open(o.dataset);
  kinect::FakenectExportParams p;
  p.fps = o.fps;
  const auto r = kinect::exportFakenect(ds, o.out, kinect::KinectCalibration::withDepthCamera(ds.camera()), p, o.overwrite);
  std::cout << "export-fakenect: " << r.frames << " frames of " << o.dataset << " to " << o.out << " (" << r.duration_s
            << " s of replay, " << r.unrepresentable << " depth readings outside the 11-bit range)\n"
            << "replay: FAKENECT_PATH=" << o.out << " LD_LIBRARY_PATH=<libdir>/fakenect demoseg segment --kinect --camera "
            << (fs::path(o.out) / "camera.json").string()
            << (ds.hasOdometry() ? " --odometry " + (fs::path(o.out) / "odometry.txt").string() : std::string()) << "\n";
  return 0;
}

void addLiveOptions(CLI::App& cmd, LiveOptions& o) {
  cmd.add_option("--odometry", o.odometry, "TUM trajectory: line k is the odometry prior of frame k (default: identity)");
  cmd.add_option("--camera", o.camera,
                 "camera.json of the depth camera, used in place of the device registration "
                 "(default: the device registration, else the nominal Kinect)");
  cmd.add_option("--timeout", o.timeout_s, "seconds without a frame that count as a stall (default 2)");
  cmd.add_option("--queue", o.queue, "frames buffered for processing; when full the oldest is dropped (default 2)")
      ->check(CLI::PositiveNumber);
}

}  // namespace

void addKinectSegmentOptions(CLI::App& cmd, SegmentOptions& o) {
  cmd.add_flag("--kinect", o.kinect, "segment the live Kinect stream (or a fakenect replay) instead of a dataset");
  cmd.add_option("--odometry", o.odometry, "with --kinect: TUM trajectory, line k = odometry prior of frame k");
  cmd.add_option("--camera", o.camera,
                 "with --kinect: camera.json of the depth camera, used in place of the device registration "
                 "(default: the device registration, else the nominal Kinect)");
  cmd.add_option("--timeout", o.timeout_s, "with --kinect: seconds without a frame that count as a stall (default 2)");
  cmd.add_option("--queue", o.queue, "with --kinect: frames buffered; when full the oldest is dropped (default 2)")
      ->check(CLI::PositiveNumber);
}

int runKinectSegment(const SegmentOptions& o) {
  if (!o.dataset.empty() || !o.cloud.empty()) throw ParameterError("--kinect takes no DATASET or --cloud");
  if (o.first != 0) throw ParameterError("--first does not apply to --kinect");
  LiveOptions live{o.odometry, o.camera, o.timeout_s, o.queue, o.frames};
  const auto caller = callerCalibration(o.camera);
  const OdometrySource odom(o.odometry);
  if (o.frames > 0) odom.require(static_cast<std::size_t>(o.frames));
  StopOnSignal signals;
  kinect::Grabber grabber(grabberParams(live));
  const auto calib = calibrationFor(caller, grabber, o.camera);
  std::size_t k = 0;
  int rc = 0;
  try {
    rc = segmentStream(o, "\"kinect\":" + std::to_string(grabber.params().device), "the Kinect",
                       static_cast<std::size_t>(std::max(o.frames, 0)), [&](Propagator& prop, FrameResult& r) {
                         auto f = nextFrame(grabber, k, o.frames);
                         if (!f) return false;
                         const auto cloud = kinect::toCloud(f->raw, calib);
                         r = prop.process(*cloud, calib.depth, odom.at(k), f->timestamp);
                         ++k;
                         return true;
                       });
  } catch (...) {
    std::cout << "kinect: " << statsLine(grabber.stats()) << "\n";
    throw;
  }
  grabber.stop();
  std::cout << "kinect: " << statsLine(grabber.stats()) << "\n";
  return rc;
}

void addKinect(CLI::App& app, Runner& run) {
  {
    auto* cmd = app.add_subcommand("record", "Record a Kinect (or a fakenect replay) into a dataset folder");
    auto o = std::make_shared<RecordOptions>();
    cmd->add_flag("--kinect", o->kinect, "record from the Kinect (required: the only source so far)");
    cmd->add_option("--frames", o->live.frames, "stop after N frames (default: until Ctrl-C)")->check(CLI::PositiveNumber);
    cmd->add_option("--out", o->out, "dataset folder to write")->required();
    cmd->add_flag("--overwrite", o->overwrite, "replace an existing dataset in --out");
    addLiveOptions(*cmd, o->live);
    cmd->callback([&run, o] { run = [o] { return runRecord(*o); }; });
  }
  {
    auto* cmd = app.add_subcommand("export-fakenect", "Write a dataset as a fakenect recording (replayable through libfreenect)");
    auto o = std::make_shared<ExportOptions>();
    cmd->add_option("dataset", o->dataset, "dataset folder (640x480)")->required();
    cmd->add_option("--out", o->out, "recording folder to write (INDEX.txt, d-*.pgm, r-*.ppm)")->required();
    cmd->add_option("--fps", o->fps, "frame rate of the replay (default 30)")->check(CLI::PositiveNumber);
    cmd->add_flag("--overwrite", o->overwrite, "replace an existing recording in --out");
    cmd->callback([&run, o] { run = [o] { return runExport(*o); }; });
  }
}

}  // namespace demoseg::tool
