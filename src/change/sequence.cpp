#include "demoseg/change/sequence.hpp"

#include <chrono>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <pcl/ModelCoefficients.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "demoseg/change/impl/diff.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/segmentation/propagator.hpp"

namespace demoseg::change {

SequencePoses readSegmentPoses(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open the segment JSON");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw IoError(path + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || !j.contains("frames") || !j["frames"].is_array())
    throw IoError(path + ": no \"frames\" array; expected the output of `demoseg segment --json`");
  SequencePoses out;
  out.source = "segment json " + path;
  for (std::size_t n = 0; n < j["frames"].size(); ++n) {
    const auto& f = j["frames"][n];
    const std::string where = path + ": frames[" + std::to_string(n) + "]";
    try {
      // An index is a frame number: a negative, fractional or huge one (get<size_t> wraps -1 to 2^64-1, and
      // resize(k + 1) then wrapped to 0 before the write at k) is an error naming it.
      if (f.contains("index") && !(f.at("index").is_number_integer() && f.at("index").get<std::int64_t>() >= 0 &&
                                   f.at("index").get<std::int64_t>() < 10000000))
        throw IoError(where + ".index: " + f.at("index").dump() + " is not a frame index (0 ... 9999999)");
      const std::size_t k = f.contains("index") ? f.at("index").get<std::size_t>() : n;
      const auto v = f.at("pose").get<std::vector<double>>();
      if (v.size() != 7) throw IoError(where + ".pose: expected 7 numbers [tx,ty,tz,qx,qy,qz,qw], got " + std::to_string(v.size()));
      if (out.T_0_k.size() <= k) {
        out.T_0_k.resize(k + 1, Pose::Identity());
        out.plane_k.resize(k + 1);
      }
      out.T_0_k[k] = poseFromTum({v[0], v[1], v[2], v[3], v[4], v[5], v[6]}, where + ".pose");
      if (f.contains("plane") && f["plane"].is_array()) {
        const auto p = f["plane"].get<std::vector<double>>();
        if (p.size() != 4) throw IoError(where + ".plane: expected 4 numbers [a,b,c,d]");
        out.plane_k[k] = Plane(Eigen::Vector4d(p[0], p[1], p[2], p[3])).orientedToward(Eigen::Vector3d::Zero());
      }
    } catch (const nlohmann::json::exception& e) {
      throw IoError(where + ": " + e.what());
    } catch (const ParameterError& e) {
      throw IoError(e.what());
    }
  }
  if (out.T_0_k.empty()) throw IoError(path + ": \"frames\" is empty");
  return out;
}

SequencePoses datasetPoses(const io::Dataset& ds) {
  SequencePoses out;
  const bool gt = ds.hasGroundTruth();
  out.source = gt ? "ground truth" : "odometry";
  const Pose T_w_0 = gt ? *ds.truePose(0) : ds.odometry(0);
  std::optional<Plane> plane_w;
  if (ds.scene() && ds.scene()->plane) plane_w = ds.scene()->plane;
  for (std::size_t k = 0; k < ds.size(); ++k) {
    const Pose T_w_k = gt ? *ds.truePose(k) : ds.odometry(k);
    out.T_0_k.push_back(T_w_0.inverse() * T_w_k);
    if (plane_w) out.plane_k.push_back(plane_w->transformed(T_w_k.inverse()).orientedToward(Eigen::Vector3d::Zero()));
    else out.plane_k.emplace_back();
  }
  return out;
}

SequencePoses propagatedPoses(const io::Dataset& ds, const std::string& variant, std::uint64_t seed) {
  PropagatorParams params = variantParams(variant);
  params.setSeed(seed);
  Propagator prop(params);
  SequencePoses out;
  out.source = "propagator " + variant;
  for (std::size_t k = 0; k < ds.size(); ++k) {
    const auto frame = ds.frame<pcl::PointXYZ>(k);
    const FrameResult r = prop.process(*frame.cloud, ds.camera(), frame.odometry, frame.timestamp);
    out.T_0_k.push_back(r.pose);
    out.plane_k.push_back(r.plane.orientedToward(Eigen::Vector3d::Zero()));
  }
  return out;
}

namespace {
// scene.json's "steps" array, or nullopt when the dataset has no scene or it holds none.
std::optional<nlohmann::json> sceneSteps(const io::Dataset& ds) {
  if (!ds.scene()) return std::nullopt;
  auto j = nlohmann::json::parse(ds.scene()->json, nullptr, false);
  if (j.is_discarded() || !j.contains("steps") || !j["steps"].is_array()) return std::nullopt;
  return std::move(j["steps"]);
}
}  // namespace

std::optional<double> trueRemovedVolume(const io::Dataset& ds, std::size_t before, std::size_t after) {
  const auto steps = sceneSteps(ds);
  if (!steps) return std::nullopt;
  std::optional<double> cb, ca;
  for (const auto& st : *steps) {
    if (!st.contains("frame") || !st.contains("cumulative_removed_volume_m3")) continue;
    const auto f = st["frame"].get<std::size_t>();
    if (f == before) cb = st["cumulative_removed_volume_m3"].get<double>();
    if (f == after) ca = st["cumulative_removed_volume_m3"].get<double>();
  }
  if (!cb || !ca) return std::nullopt;
  return *ca - *cb;
}

std::optional<double> trueRemovedVolumeInView(const io::Dataset& ds, std::size_t before, std::size_t after) {
  const auto steps = after == before + 1 ? sceneSteps(ds) : std::nullopt;
  if (!steps) return std::nullopt;
  for (const auto& st : *steps) {
    const auto frame = st.find("frame");
    if (frame == st.end() || !frame->is_number_integer() || frame->get<long long>() != static_cast<long long>(after)) continue;
    const auto it = st.find("removed_volume_in_view_m3");
    if (it == st.end() || !it->is_number() || it->get<double>() < 0) return std::nullopt;
    return it->get<double>();
  }
  return std::nullopt;
}

Plane fitWallPlane(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, double distance_m) {
  auto dense = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : *cloud)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) dense->push_back(p);
  if (dense->size() < 3) throw DataError("fitWallPlane: fewer than 3 finite points");
  // Thin to 1 cm first: RANSAC's cost is per point, and the wall dominates at any density.
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(dense);
  grid.setLeafSize(0.01f, 0.01f, 0.01f);
  pcl::PointCloud<pcl::PointXYZ> thin;
  grid.filter(thin);
  pcl::SACSegmentation<pcl::PointXYZ> seg;  // PCL seeds its sampler with a constant unless told otherwise
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(distance_m);
  seg.setMaxIterations(1000);
  seg.setOptimizeCoefficients(true);
  seg.setInputCloud(thin.makeShared());
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coeffs;
  seg.segment(inliers, coeffs);
  if (inliers.indices.size() < 3 || coeffs.values.size() != 4)
    throw DataError("fitWallPlane: RANSAC found no plane within " + std::to_string(distance_m) + " m");
  const Eigen::Vector3d sensor = cloud->sensor_origin_.head<3>().cast<double>();
  return Plane(Eigen::Vector4d(coeffs.values[0], coeffs.values[1], coeffs.values[2], coeffs.values[3])).orientedToward(sensor);
}

SequenceReport runSequence(const io::Dataset& ds, const SequencePoses& poses, const Plane& plane0,
                           const DiffParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  if (ds.size() < 2) throw DataError(ds.folder() + ": progress needs at least 2 frames, the dataset has " + std::to_string(ds.size()));
  if (poses.T_0_k.size() < ds.size())
    throw DataError(ds.folder() + ": poses (" + poses.source + ") cover " + std::to_string(poses.T_0_k.size()) +
                    " frames, the dataset has " + std::to_string(ds.size()));
  const ChangeDetector detector(params);
  SequenceReport rep;
  rep.poses_source = poses.source;
  ProgressParams pp;
  pp.cell_m = params.voxel_m;
  ProgressTracker tracker(plane0, pp);
  auto prev = ds.frame<pcl::PointXYZ>(0).cloud;
  tracker.setInitial(toScan<pcl::PointXYZ>(prev, Pose::Identity(), ds.folder() + " frame 0"));
  rep.initial_wall_area_m2 = tracker.initialWallArea();
  for (std::size_t k = 1; k < ds.size(); ++k) {
    auto cur = ds.frame<pcl::PointXYZ>(k).cloud;
    // The diff lives in frame k-1; its plane is frame 0's plane carried there by the poses.
    const Pose T_prev_cur = poses.T_0_k[k - 1].inverse() * poses.T_0_k[k];
    const Plane plane_prev = plane0.transformed(poses.T_0_k[k - 1].inverse());
    DiffInput<pcl::PointXYZ> in{prev, cur, T_prev_cur, plane_prev};
    SequenceStep step;
    step.before = k - 1;
    step.after = k;
    step.diff = detector.run(in);
    step.progress = tracker.addStep(step.diff, poses.T_0_k[k - 1]);
    step.diff.cells.clear();  // kept in the tracker; the report carries figures
    step.diff.xor_points.clear();
    rep.steps.push_back(std::move(step));
    prev = cur;
  }
  rep.front_view = tracker.frontView();
  rep.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace demoseg::change
