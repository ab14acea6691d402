#include "demoseg/eval/benchmark.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <pcl/point_types.h>

#include "demoseg/core/error.hpp"
#include "demoseg/eval/metrics.hpp"
#include "demoseg/registration/preprocess.hpp"

namespace demoseg::eval {

Stat stat(const std::vector<double>& values) {
  std::vector<double> v;
  for (double x : values)
    if (std::isfinite(x)) v.push_back(x);
  Stat s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / v.size();
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(ss / (v.size() - 1)) : 0.0;
  std::sort(v.begin(), v.end());
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  // Nearest-rank 95th percentile: an observed value, as a frame-time budget is judged.
  s.p95 = v[std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * v.size())) - 1)];
  s.max = v.back();
  return s;
}

FrameScore scoreFrame(const io::Dataset& ds, std::size_t k, const FrameResult& r, const ScanView& view,
                      const PropagatorParams& params, bool ransac_truth) {
  FrameScore f;
  f.index = k;
  f.status = toString(r.status);
  f.time_ms = r.time_ms;
  f.stages_ms = r.stages_ms;
  f.icp_iterations = r.icp_iterations;
  f.obstacles = r.obstacles.size();
  for (const auto& o : r.obstacles) f.cylinders += o.type == Obstacle::Type::Cylinder;

  const auto labels = ds.labels(k);
  const auto true_k = ds.truePose(k);
  const auto true_0 = ds.truePose(0);
  if (true_k && true_0) {
    const Pose truth = true_0->inverse() * *true_k;
    const Pose odom = ds.odometry(0).inverse() * ds.odometry(k);
    const PoseError pe = poseError(r.pose, truth), oe = poseError(odom, truth);
    f.pose_err_mm = 1000 * pe.translation_m;
    f.pose_err_deg = pe.rotation_deg;
    f.odom_err_mm = 1000 * oe.translation_m;
    f.odom_err_deg = oe.rotation_deg;
  }
  if (labels) f.seg_index_pct = segmentationIndex(r.labels, *labels).percent();
  if (labels && true_k && ds.scene() && ds.scene()->plane) {
    const Pose T_cam_world = true_k->inverse();
    const Plane truth = ds.scene()->plane->transformed(T_cam_world);
    if (const auto c = wallCentre(view, *labels, truth)) {
      const auto d = planeDisplacement(r.plane, truth, *c);
      f.angle_deg = d.angle_deg;
      f.offset_mm = 1000 * d.offset_m;
    }
    std::vector<Cylinder> cyl;
    for (const auto& c : ds.scene()->cylinders) cyl.push_back(c.transformed(T_cam_world));
    const ObstacleCheck oc = checkObstacles(r.obstacles, cyl, view, *labels);
    f.obstacles_missed = oc.missed;
    f.obstacles_spurious = oc.spurious;
    f.obstacle_error = oc.error();
  }
  if (ransac_truth) {
    // The paper's ground truth: RANSAC planar matching on this very frame. It only works while the wall
    // is planar; on an excavated wall it fails or finds the wrong plane, which is the point of the exact one.
    try {
      const WallPlaneResult w = detectWallPlane(view, params.wall, params.registration.noise);
      const LabelImage rl = classifyPoints(view, w.plane, &w.region, params.classify, params.registration.noise);
      if (const auto c = wallCentre(view, rl, w.plane)) {
        const auto d = planeDisplacement(r.plane, w.plane, *c);
        f.ransac_angle_deg = d.angle_deg;
        f.ransac_offset_mm = 1000 * d.offset_m;
      }
      // Only the plane-based split is compared: pixels both label wall or obstacle (the wall regions of
      // the two methods differ at their edges, and that is not what this ground truth measures).
      LabelImage est = r.labels, ref = rl;
      for (std::size_t i = 0; i < est.data.size(); ++i) {
        const bool both = (est.data[i] == kWall || est.data[i] == kObstacle) && (ref.data[i] == kWall || ref.data[i] == kObstacle);
        if (!both) est.data[i] = ref.data[i] = kNoReading;
      }
      f.ransac_seg_index_pct = segmentationIndex(est, ref).percent();
    } catch (const DataError&) {
    }
  }
  return f;
}

VariantScore runPipeline(const io::Dataset& ds, const std::string& name, const PipelineFrame& process,
                         const PropagatorParams& params, const BenchOptions& o) {
  VariantScore vs;
  vs.variant = name;
  vs.threads = o.threads;
  const std::size_t n = o.max_frames ? std::min(o.max_frames, ds.size()) : ds.size();
  ScanParams scan = params.scan;
  scan.compute_normals = false;  // the scorer needs points and voxel samples only
  for (std::size_t k = 0; k < n; ++k) {
    // The timed path starts from the decoded depth image, as a driver delivers it; decoding the PNG is I/O.
    const auto t_io = std::chrono::steady_clock::now();
    const DepthImage depth = ds.depth(k);
    const double io_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_io).count();
    const FrameResult r = process(depth, k);
    const ScanView view = prepareScan(depth, ds.camera(), scan, ds.odometry(k), ds.timestamp(k));
    vs.frames.push_back(scoreFrame(ds, k, r, view, params, o.ransac_truth));
    vs.frames.back().io_ms = io_ms;
    if (std::find(o.keep_frames.begin(), o.keep_frames.end(), k) != o.keep_frames.end()) vs.kept.push_back(r);
    if (o.progress) o.progress(k + 1, n);
  }
  auto col = [&](double FrameScore::*m) {
    std::vector<double> v;
    for (const auto& f : vs.frames) v.push_back(f.*m);
    return stat(v);
  };
  vs.time_ms = col(&FrameScore::time_ms);
  vs.io_ms = col(&FrameScore::io_ms);
  std::map<std::string, std::vector<double>> stages;
  for (const auto& f : vs.frames)
    for (const auto& [name, ms] : f.stages_ms) stages[name].push_back(ms);
  for (const auto& [name, v] : stages) vs.stages_ms[name] = stat(v);
  vs.angle_deg = col(&FrameScore::angle_deg);
  vs.offset_mm = col(&FrameScore::offset_mm);
  vs.seg_index_pct = col(&FrameScore::seg_index_pct);
  vs.pose_err_mm = col(&FrameScore::pose_err_mm);
  vs.pose_err_deg = col(&FrameScore::pose_err_deg);
  vs.odom_err_mm = col(&FrameScore::odom_err_mm);
  vs.ransac_angle_deg = col(&FrameScore::ransac_angle_deg);
  vs.ransac_offset_mm = col(&FrameScore::ransac_offset_mm);
  vs.ransac_seg_index_pct = col(&FrameScore::ransac_seg_index_pct);
  for (const auto& f : vs.frames) {
    vs.errors += f.obstacle_error;
    vs.lost += f.status == "lost";
    vs.feedback += f.status == "feedback";
    if (std::isfinite(f.pose_err_mm) && std::isfinite(f.odom_err_mm)) {
      const double e = f.pose_err_mm - f.odom_err_mm;
      vs.worst_pose_excess_mm = std::isfinite(vs.worst_pose_excess_mm) ? std::max(vs.worst_pose_excess_mm, e) : e;
    }
  }
  return vs;
}

VariantScore runVariant(const io::Dataset& ds, const std::string& variant, const BenchOptions& o) {
  PropagatorParams params = variantParams(variant);
  params.setSeed(o.seed);
  params.threads = o.threads;
  if (!o.slide_search) params.max_slide_m = 0;
  Propagator prop(params);
  return runPipeline(
      ds, variant,
      [&](const DepthImage& depth, std::size_t k) {
        return prop.process(depth, ds.camera(), ds.odometry(k), ds.timestamp(k));
      },
      params, o);
}

}  // namespace demoseg::eval
