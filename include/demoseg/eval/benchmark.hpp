#pragma once
// The paper's Table 1 / Fig. 9 evaluation: run a propagator variant over a dataset and measure, per frame,
// plane displacement, segmentation index, pose error and obstacle errors, against the simulator's exact
// ground truth and against the paper's own ground truth (RANSAC planar matching run on each frame).
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "demoseg/io/dataset.hpp"
#include "demoseg/segmentation/propagator.hpp"

namespace demoseg::eval {

struct FrameScore {
  std::size_t index = 0;
  std::string status;
  double time_ms = 0.0;                    ///< from the decoded depth image to labels and primitives
  double io_ms = 0.0;                      ///< reading and decoding the depth PNG (reported apart)
  std::map<std::string, double> stages_ms;
  int icp_iterations = 0;
  // exact ground truth (NaN when the dataset has none)
  double angle_deg = NAN, offset_mm = NAN, seg_index_pct = NAN;
  double pose_err_mm = NAN, pose_err_deg = NAN;  ///< estimated pose (camera k -> 0) vs truth
  double odom_err_mm = NAN, odom_err_deg = NAN;  ///< the odometry's own, same terms
  int obstacles_missed = 0, obstacles_spurious = 0;
  bool obstacle_error = false;
  std::size_t obstacles = 0, cylinders = 0;
  // the paper's RANSAC ground truth (NaN when RANSAC finds no wall on the frame)
  double ransac_angle_deg = NAN, ransac_offset_mm = NAN, ransac_seg_index_pct = NAN;
};

struct Stat {
  double mean = NAN, std = NAN, median = NAN, p95 = NAN, max = NAN;
  std::size_t n = 0;
};
Stat stat(const std::vector<double>& values);  ///< ignores NaN

struct VariantScore {
  std::string variant;
  std::vector<FrameScore> frames;
  Stat time_ms, io_ms, angle_deg, offset_mm, seg_index_pct, pose_err_mm, pose_err_deg, odom_err_mm;
  Stat ransac_angle_deg, ransac_offset_mm, ransac_seg_index_pct;
  std::map<std::string, Stat> stages_ms;  ///< per stage, over the frames that ran it
  int threads = 1;
  int errors = 0;  ///< frames with an obstacle error
  int lost = 0, feedback = 0;
  double worst_pose_excess_mm = NAN;  ///< max over frames of (pose error - odometry error)
  std::vector<FrameResult> kept;      ///< full results of BenchOptions::keep_frames, for pictures
};

struct BenchOptions {
  std::size_t max_frames = 0;  ///< 0 = all
  std::uint64_t seed = 42;
  bool ransac_truth = true;
  int threads = 1;  ///< PropagatorParams::threads
  bool slide_search = true;  ///< false: PropagatorParams::max_slide_m = 0 (the ablation)
  std::vector<std::size_t> keep_frames;  ///< keep these frames' full results (labels, primitives)
  std::function<void(std::size_t done, std::size_t total)> progress;
};

/// One pipeline's frame: from the decoded depth image of frame k to its result (time_ms and stages_ms set by
/// the pipeline, everything after the decoding included).
using PipelineFrame = std::function<FrameResult(const DepthImage& depth, std::size_t k)>;

/// Runs `frame` over the dataset's frames and scores each against the ground truth (scoring and PNG decoding
/// outside the timing; `scoring` gives the scorer's view and RANSAC-truth parameters). The shared loop of
/// runVariant() and the PCL reference pipelines.
VariantScore runPipeline(const io::Dataset& ds, const std::string& name, const PipelineFrame& frame,
                         const PropagatorParams& scoring, const BenchOptions& options);

/// Throws IoError/DataError for unreadable datasets or a first frame without a wall.
VariantScore runVariant(const io::Dataset& ds, const std::string& variant, const BenchOptions& options = {});

/// Scores one frame result against the dataset's ground truth for frame k.
FrameScore scoreFrame(const io::Dataset& ds, std::size_t k, const FrameResult& r, const ScanView& view,
                      const PropagatorParams& params, bool ransac_truth);

}  // namespace demoseg::eval
