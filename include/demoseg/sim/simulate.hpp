#pragma once
// One call from a scenario name to a dataset folder (DESIGN.md, "Dataset folder"): what `demoseg simulate`
// runs. Deterministic: the same parameters give byte-identical files.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "demoseg/core/image.hpp"
#include "demoseg/sim/kinect.hpp"

namespace demoseg::sim {

struct SimulateParams {
  std::string scenario = "mockup";
  std::optional<int> frames;   ///< unset = the scenario's default (mockup 30, excavation 12, volume-pair 2)
  std::uint64_t seed = 1;
  std::string out;             ///< dataset folder; created if missing, must not already hold a dataset ...
  bool overwrite = false;      ///< ... unless this is set (only the dataset's own files are replaced)
  KinectParams kinect;
  std::vector<int> preview_frames;  ///< frames for the preview mosaic; empty = first, middle, last
  std::string preview;         ///< PNG path for the mosaic; empty = none
  /// Checks scenario, frames, kinect; throws ParameterError naming the bad value.
  void validate() const;
};

struct SimulateResult {
  int frames = 0;
  double render_ms_mean = 0, render_ms_max = 0;  ///< ray casting + sensor model per frame (single thread)
  double total_ms = 0;
  std::uint64_t bytes = 0;                        ///< size of the written dataset folder
};

/// Runs the scenario and writes the dataset; `progress(k)` is called after frame k is written.
SimulateResult simulate(const SimulateParams& params, const std::function<void(int)>& progress = {});

/// Mosaic of frames: one column per frame, rows RGB / depth (false colour, black = no reading) / labels, each
/// tile at half resolution. Read from the dataset folder so that it shows exactly what was written.
RgbImage previewMosaic(const std::string& dataset_folder, const std::vector<int>& frames);

}  // namespace demoseg::sim
