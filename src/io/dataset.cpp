#include "demoseg/io/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <pcl/point_types.h>

#include "demoseg/core/error.hpp"
#include "demoseg/io/backproject.hpp"
#include "demoseg/io/png.hpp"
#include "demoseg/io/text.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace demoseg::io {

std::string frameName(std::size_t k) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06zu", k);
  return buf;
}

namespace {

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw IoError(path + ": read error");
  return s.str();
}

json parseJson(const std::string& text, const std::string& where) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw IoError(where + ": malformed JSON at byte " + std::to_string(e.byte) + " (" + e.what() + ")");
  } catch (const json::exception& e) {
    // A number beyond double's range ("1e400") is json::out_of_range, not a parse_error (fuzz_camera_json).
    throw IoError(where + ": malformed JSON (" + e.what() + ")");
  }
}

double number(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw IoError(where + ": missing field \"" + key + "\"");
  const json& v = j.at(key);
  if (!v.is_number()) throw IoError(where + ": field \"" + key + "\" must be a number, got " + v.dump());
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw IoError(where + ": field \"" + key + "\" is not finite");
  return d;
}

int integer(const json& j, const char* key, const std::string& where) {
  const double d = number(j, key, where);
  if (d != std::floor(d) || d < 1 || d > 100000) {
    throw IoError(where + ": field \"" + key + "\" must be a positive integer, got " + j.at(key).dump());
  }
  return static_cast<int>(d);
}

Eigen::Vector3d vec3(const json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j.at(key).is_array() || j.at(key).size() != 3) {
    throw IoError(where + ": \"" + key + "\" must be an array of 3 numbers");
  }
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!j.at(key)[i].is_number()) throw IoError(where + ": \"" + key + "\" must hold numbers");
    v[i] = j.at(key)[i].get<double>();
  }
  if (!v.allFinite()) throw IoError(where + ": \"" + key + "\" is not finite");
  return v;
}

std::vector<StampedPose> readTrajectoryFor(const std::string& path, std::size_t frames) {
  auto poses = readTumTrajectory(path);
  if (poses.size() < frames) {
    throw IoError(path + ": " + std::to_string(poses.size()) + " poses for " + std::to_string(frames) +
                  " frames (one line per frame is required)");
  }
  return poses;
}

struct ListEntry {
  double t;
  std::string file;
};

// TUM's rgb.txt / depth.txt: "timestamp filename" lines, '#' comments.
std::vector<ListEntry> readTumList(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open");
  std::vector<ListEntry> out;
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto f = splitFields(line);
    if (f.empty() || f[0][0] == '#') continue;
    const std::string where = path + ":" + std::to_string(n);
    if (f.size() != 2) throw IoError(where + ": expected \"timestamp filename\"");
    out.push_back({parseDouble(f[0], where), f[1]});
  }
  return out;
}

// Nearest timestamp within max_dt (TUM's associate.py uses 0.02 s); -1 if none.
template <typename T, typename GetT>
long nearest(const std::vector<T>& v, double t, double max_dt, GetT get) {
  long best = -1;
  double best_dt = max_dt;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double dt = std::abs(get(v[i]) - t);
    if (dt <= best_dt) {
      best_dt = dt;
      best = static_cast<long>(i);
    }
  }
  return best;
}

}  // namespace

CameraIntrinsics readCameraJson(const std::string& path) {
  const json j = parseJson(readText(path), path);
  if (!j.is_object()) throw IoError(path + ": expected a JSON object");
  CameraIntrinsics c;
  c.width = integer(j, "width", path);
  c.height = integer(j, "height", path);
  if (static_cast<std::int64_t>(c.width) * c.height > (std::int64_t{1} << 26)) {
    throw IoError(path + ": camera " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                  " has more pixels than the 67108864 demoseg reads (corrupt file?)");
  }
  c.fx = number(j, "fx", path);
  c.fy = number(j, "fy", path);
  c.cx = number(j, "cx", path);
  c.cy = number(j, "cy", path);
  c.depth_scale = number(j, "depth_scale", path);
  try {
    c.validate(path);
  } catch (const ParameterError& e) {
    throw IoError(e.what());
  }
  return c;
}

std::string cameraToJson(const CameraIntrinsics& c) {
  json j = {{"width", c.width}, {"height", c.height}, {"fx", c.fx},         {"fy", c.fy},
            {"cx", c.cx},       {"cy", c.cy},         {"depth_scale", c.depth_scale}};
  return j.dump(2) + "\n";
}

SceneTruth parseSceneJson(const std::string& text, const std::string& where) {
  const json j = parseJson(text, where);
  if (!j.is_object()) throw IoError(where + ": expected a JSON object");
  SceneTruth s;
  s.json = text;
  if (j.contains("plane")) {
    const json& p = j.at("plane");
    if (!p.is_array() || p.size() != 4) throw IoError(where + ": \"plane\" must be [a,b,c,d]");
    Eigen::Vector4d c;
    for (int i = 0; i < 4; ++i) {
      if (!p[i].is_number()) throw IoError(where + ": \"plane\" must hold numbers");
      c[i] = p[i].get<double>();
    }
    try {
      s.plane = Plane(c);
    } catch (const ParameterError& e) {
      throw IoError(where + ": \"plane\": " + e.what());
    }
  }
  if (j.contains("obstacles")) {
    if (!j.at("obstacles").is_array()) throw IoError(where + ": \"obstacles\" must be an array");
    std::size_t i = 0;
    for (const json& o : j.at("obstacles")) {
      const std::string ow = where + ": obstacles[" + std::to_string(i++) + "]";
      if (!o.is_object()) throw IoError(ow + " must be an object");
      if (o.contains("type") && !o.at("type").is_string()) throw IoError(ow + ": \"type\" must be a string");
      if (o.value("type", std::string()) != "cylinder") continue;  // other primitives: later modules
      Cylinder c;
      c.point = vec3(o, "point", ow);
      c.direction = vec3(o, "direction", ow);
      // stableNorm, not norm(): squaring [1e308,0,0] overflows, and normalize() then returns zeros.
      const double dn = c.direction.stableNorm();
      if (!(dn > 0)) throw IoError(ow + ": \"direction\" is zero");
      c.direction /= dn;
      c.radius = number(o, "radius", ow);
      c.length = number(o, "length", ow);
      if (c.radius <= 0 || c.length <= 0) throw IoError(ow + ": radius and length must be > 0");
      s.cylinders.push_back(c);
    }
  }
  return s;
}

Dataset Dataset::open(const std::string& folder) {
  if (!fs::is_directory(folder)) throw IoError(folder + ": dataset folder does not exist");
  Dataset ds;
  ds.folder_ = folder;
  const fs::path root(folder);

  if (fs::exists(root / "depth.txt")) {
    // TUM RGB-D benchmark sequence. Default intrinsics are TUM's ROS defaults unless camera.json overrides.
    ds.format_ = Format::TumRgbd;
    ds.camera_ = CameraIntrinsics{640, 480, 525.0, 525.0, 319.5, 239.5, 5000.0};
    if (fs::exists(root / "camera.json")) ds.camera_ = readCameraJson((root / "camera.json").string());
    const auto depth = readTumList((root / "depth.txt").string());
    if (depth.empty()) throw IoError((root / "depth.txt").string() + ": lists no depth images");
    std::vector<ListEntry> rgb;
    if (fs::exists(root / "rgb.txt")) rgb = readTumList((root / "rgb.txt").string());
    std::vector<StampedPose> gt;
    if (fs::exists(root / "groundtruth.txt")) gt = readTumTrajectory((root / "groundtruth.txt").string());
    bool all_gt = !gt.empty();
    std::vector<Pose> truth;
    for (const auto& d : depth) {
      ds.timestamps_.push_back(d.t);
      ds.depth_files_.push_back((root / d.file).string());
      const long r = nearest(rgb, d.t, 0.02, [](const ListEntry& e) { return e.t; });
      ds.rgb_files_.push_back(r >= 0 ? (root / rgb[r].file).string() : std::string());
      const long g = nearest(gt, d.t, 0.02, [](const StampedPose& p) { return p.timestamp; });
      if (g < 0) all_gt = false; else truth.push_back(gt[g].pose);
    }
    if (std::all_of(ds.rgb_files_.begin(), ds.rgb_files_.end(), [](const std::string& s) { return s.empty(); })) {
      ds.rgb_files_.clear();
    }
    // A partial association would silently misalign poses and frames, so ground truth is all or nothing.
    if (all_gt) ds.truth_ = truth;
    ds.odometry_.assign(ds.depth_files_.size(), Pose::Identity());
    ds.has_odometry_ = false;
    return ds;
  }

  ds.format_ = Format::Demoseg;
  ds.camera_ = readCameraJson((root / "camera.json").string());
  const fs::path depth_dir = root / "depth";
  if (!fs::is_directory(depth_dir)) throw IoError(depth_dir.string() + ": missing depth/ folder");
  // Frames are numbered from 000000 with no gaps: count the run, then make sure nothing lies beyond it.
  std::size_t n = 0;
  while (fs::exists(depth_dir / (frameName(n) + ".png"))) ++n;
  std::size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(depth_dir)) {
    if (e.path().extension() == ".png") ++pngs;
  }
  if (n == 0) throw IoError(depth_dir.string() + ": no frames (expected depth/000000.png ...)");
  if (pngs != n) {
    throw IoError(depth_dir.string() + ": frame " + frameName(n) + ".png is missing but " +
                  std::to_string(pngs - n) + " later depth images exist (frames must have no gaps)");
  }
  for (std::size_t k = 0; k < n; ++k) ds.depth_files_.push_back((depth_dir / (frameName(k) + ".png")).string());
  auto optionalDir = [&](const char* sub, std::vector<std::string>& files) {
    const fs::path dir = root / sub;
    if (!fs::is_directory(dir)) return;
    for (std::size_t k = 0; k < n; ++k) {
      const fs::path f = dir / (frameName(k) + ".png");
      if (!fs::exists(f)) throw IoError(f.string() + ": missing (" + sub + "/ must have one image per frame)");
      files.push_back(f.string());
    }
  };
  optionalDir("rgb", ds.rgb_files_);
  optionalDir("labels", ds.label_files_);

  const auto odom = readTrajectoryFor((root / "odometry.txt").string(), n);
  for (std::size_t k = 0; k < n; ++k) {
    ds.timestamps_.push_back(odom[k].timestamp);
    ds.odometry_.push_back(odom[k].pose);
  }
  ds.has_odometry_ = true;
  if (fs::exists(root / "groundtruth.txt")) {
    const auto gt = readTrajectoryFor((root / "groundtruth.txt").string(), n);
    for (std::size_t k = 0; k < n; ++k) ds.truth_.push_back(gt[k].pose);
  }
  if (fs::exists(root / "scene.json")) {
    const std::string p = (root / "scene.json").string();
    ds.scene_ = parseSceneJson(readText(p), p);
  }
  return ds;
}

void Dataset::checkIndex(std::size_t k) const {
  if (k >= size()) {
    throw ParameterError(folder_ + ": frame " + std::to_string(k) + " requested, the dataset has " +
                         std::to_string(size()) + " frames");
  }
}

double Dataset::timestamp(std::size_t k) const {
  checkIndex(k);
  return timestamps_[k];
}
Pose Dataset::odometry(std::size_t k) const {
  checkIndex(k);
  return odometry_[k];
}
std::optional<Pose> Dataset::truePose(std::size_t k) const {
  checkIndex(k);
  if (truth_.empty()) return std::nullopt;
  return truth_[k];
}
std::string Dataset::depthPath(std::size_t k) const {
  checkIndex(k);
  return depth_files_[k];
}

DepthImage Dataset::depth(std::size_t k) const {
  checkIndex(k);
  if (!fs::exists(depth_files_[k])) throw IoError(depth_files_[k] + ": missing (frame " + std::to_string(k) + ")");
  return readPng16(depth_files_[k], {camera_.width, camera_.height});
}
std::optional<RgbImage> Dataset::rgb(std::size_t k) const {
  checkIndex(k);
  if (rgb_files_.empty() || rgb_files_[k].empty()) return std::nullopt;
  return readPngRgb(rgb_files_[k], {camera_.width, camera_.height});
}
std::optional<LabelImage> Dataset::labels(std::size_t k) const {
  checkIndex(k);
  if (label_files_.empty()) return std::nullopt;
  LabelImage l = readPngGray8(label_files_[k], {camera_.width, camera_.height});
  for (std::uint8_t v : l.data) {
    if (v > kOther) throw IoError(label_files_[k] + ": label value " + std::to_string(v) + " is not a dataset code (0..3)");
  }
  return l;
}

template <typename PointT>
Frame<PointT> Dataset::frame(std::size_t k) const {
  Frame<PointT> f;
  f.index = k;
  f.timestamp = timestamp(k);
  const DepthImage d = depth(k);
  const auto c = rgb(k);
  f.cloud = backproject<PointT>(d, camera_, c ? &*c : nullptr);
  f.odometry = odometry(k);
  f.true_pose = truePose(k);
  f.labels = labels(k);
  return f;
}

template Frame<pcl::PointXYZ> Dataset::frame<pcl::PointXYZ>(std::size_t) const;
template Frame<pcl::PointXYZRGB> Dataset::frame<pcl::PointXYZRGB>(std::size_t) const;

// ---------------------------------------------------------------------------------------------------------

DatasetWriter::DatasetWriter(const std::string& folder, const CameraIntrinsics& camera)
    : folder_(folder), camera_(camera) {
  camera_.validate("DatasetWriter(" + folder + ")");
  std::error_code ec;
  for (const char* sub : {"depth", "rgb", "labels"}) {
    fs::create_directories(fs::path(folder) / sub, ec);
    if (ec) throw OutputError(folder + ": cannot create dataset folder (" + ec.message() + ")");
  }
  const std::string cam = (fs::path(folder) / "camera.json").string();
  std::ofstream out(cam, std::ios::binary | std::ios::trunc);
  out << cameraToJson(camera_);
  if (!out) throw OutputError(cam + ": cannot write");
}

DatasetWriter::~DatasetWriter() {
  try {
    finish();
  } catch (...) {
    // Destructors must not throw; call finish() explicitly to see errors.
  }
}

void DatasetWriter::writeFrame(double timestamp, const DepthImage& depth, const Pose& odometry,
                               const RgbImage* rgb, const LabelImage* labels, const Pose* true_pose) {
  if (finished_) throw ParameterError(folder_ + ": writeFrame after finish()");
  if (depth.width != camera_.width || depth.height != camera_.height) {
    throw ParameterError(folder_ + ": depth image size differs from camera.json");
  }
  const std::size_t k = odometry_.size();
  if (!truth_.empty() && truth_.size() != k) throw ParameterError(folder_ + ": true poses must be given for all frames or none");
  if (true_pose && truth_.size() != k) throw ParameterError(folder_ + ": true poses must be given for all frames or none");
  const fs::path root(folder_);
  const std::string name = frameName(k) + ".png";
  writePng16((root / "depth" / name).string(), depth);
  if (rgb) writePngRgb((root / "rgb" / name).string(), *rgb);
  if (labels) writePngGray8((root / "labels" / name).string(), *labels);
  odometry_.push_back({timestamp, odometry});
  if (true_pose) truth_.push_back({timestamp, *true_pose});
}

void DatasetWriter::writeScene(const std::string& json_text) {
  const std::string p = (fs::path(folder_) / "scene.json").string();
  parseSceneJson(json_text, p);  // never write a scene.json our own reader would reject
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << json_text;
  if (!out) throw OutputError(p + ": cannot write");
}

void DatasetWriter::finish() {
  if (finished_) return;
  finished_ = true;
  const fs::path root(folder_);
  writeTumTrajectory((root / "odometry.txt").string(), odometry_);
  if (!truth_.empty()) writeTumTrajectory((root / "groundtruth.txt").string(), truth_);
  // Empty optional folders would make the reader expect images there.
  for (const char* sub : {"rgb", "labels"}) {
    std::error_code ec;
    if (fs::is_empty(root / sub, ec)) fs::remove(root / sub, ec);
  }
}

}  // namespace demoseg::io
