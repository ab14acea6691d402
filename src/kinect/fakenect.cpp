#include "demoseg/kinect/fakenect.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "demoseg/core/error.hpp"
#include "demoseg/io/trajectory.hpp"

namespace fs = std::filesystem;

namespace demoseg::kinect {
namespace {

void writeFile(const fs::path& path, const std::string& header, const void* data, std::size_t bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << header;
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  if (!out) throw OutputError(path.string() + ": cannot write the fakenect file");
}

}  // namespace

std::string fakenectFileName(char type, double seconds, std::uint32_t ticks) {
  const char* ext = type == 'd' ? "pgm" : type == 'r' ? "ppm" : "dump";
  char buf[96];
  std::snprintf(buf, sizeof buf, "%c-%f-%u.%s", type, seconds, static_cast<unsigned>(ticks), ext);
  return buf;
}

FakenectExportResult exportFakenect(const io::Dataset& ds, const std::string& folder, const KinectCalibration& calib,
                                    const FakenectExportParams& p, bool overwrite) {
  calib.validate();
  if (!(p.fps > 0) || !(p.lead_in_s >= 0) || !(p.start_s > 0) || p.ticks_per_frame == 0)
    throw ParameterError("export-fakenect: fps, start time and tick step must be > 0 and the lead-in >= 0");
  if (ds.camera().width != kWidth || ds.camera().height != kHeight)
    throw IoError(ds.folder() + ": fakenect replays 640x480 only, the dataset is " +
                         std::to_string(ds.camera().width) + "x" + std::to_string(ds.camera().height));
  const fs::path dir(folder);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw OutputError(folder + ": cannot create the recording folder");
  if (fs::exists(dir / "INDEX.txt") && !overwrite)
    throw OutputError(folder + ": already holds a fakenect recording (INDEX.txt; pass --overwrite to replace it)");
  // Replace a previous recording completely: fakenect only reads INDEX.txt, but stale frames would confuse.
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.size() > 2 && (n[0] == 'd' || n[0] == 'r' || n[0] == 'a') && n[1] == '-') fs::remove(e.path());
  }
  std::ofstream index(dir / "INDEX.txt", std::ios::trunc);
  if (!index) throw OutputError((dir / "INDEX.txt").string() + ": cannot create");
  const unsigned char tilt[kFakenectTiltStateBytes] = {};  // the dataset has no accelerometer: level, at rest
  const std::string a0 = fakenectFileName('a', p.start_s, 0), a1 = fakenectFileName('a', p.start_s + p.lead_in_s, 0);
  writeFile(dir / a0, "", tilt, sizeof tilt);
  writeFile(dir / a1, "", tilt, sizeof tilt);
  index << a0 << "\n" << a1 << "\n";
  FakenectExportResult res;
  const std::string pgm = "P5 640 480 65535\n", ppm = "P6 640 480 255\n";
  std::vector<unsigned char> bytes(static_cast<std::size_t>(kWidth) * kHeight * 2);
  for (std::size_t k = 0; k < ds.size(); ++k) {
    const double t = p.start_s + p.lead_in_s + static_cast<double>(k) / p.fps;
    const std::uint32_t ticks = p.first_ticks + static_cast<std::uint32_t>(k) * p.ticks_per_frame;
    const DepthImage depth = ds.depth(k);
    const auto raw = rawFromDepthImage(depth, calib);
    for (std::size_t i = 0; i < raw.size(); ++i) {
      res.unrepresentable += depth.data[i] != 0 && raw[i] == DepthModel::kNoReading;
      bytes[2 * i] = static_cast<unsigned char>(raw[i] & 0xff);  // little-endian, whatever the host
      bytes[2 * i + 1] = static_cast<unsigned char>(raw[i] >> 8);
    }
    const auto rgb = ds.rgb(k);
    const std::vector<std::uint8_t> colour =
        rgb ? rgbCameraImage(depth, *rgb, calib) : std::vector<std::uint8_t>(static_cast<std::size_t>(kWidth) * kHeight * 3, 0);
    const std::string dn = fakenectFileName('d', t, ticks), rn = fakenectFileName('r', t, ticks);
    writeFile(dir / dn, pgm, bytes.data(), bytes.size());
    writeFile(dir / rn, ppm, colour.data(), colour.size());
    index << dn << "\n" << rn << "\n";
    ++res.frames;
    res.duration_s = t - p.start_s;
  }
  index.close();
  if (!index) throw OutputError((dir / "INDEX.txt").string() + ": write failed");
  // Beside the recording (fakenect reads only what INDEX.txt lists): the depth camera and the odometry, so
  // that a replay can be segmented exactly like the dataset (`segment --kinect --camera --odometry`).
  std::ofstream cam(dir / "camera.json", std::ios::trunc);
  cam << io::cameraToJson(calib.depth) << "\n";
  if (!cam) throw OutputError((dir / "camera.json").string() + ": write failed");
  if (ds.hasOdometry()) {
    std::vector<io::StampedPose> odom;
    for (std::size_t k = 0; k < ds.size(); ++k) odom.push_back({ds.timestamp(k), ds.odometry(k)});
    io::writeTumTrajectory((dir / "odometry.txt").string(), odom);
  }
  return res;
}

}  // namespace demoseg::kinect
