#pragma once
// What `demoseg demolish` does around the loop, shared by the simulator's run (cmd_demolish.cpp) and the run
// over ROS (cmd_demolish_ros.cpp): the run folder, the per-step views, the progress bar, the summary line.
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "demoseg/autonomy/demolition.hpp"
#include "demoseg/autonomy/report.hpp"

namespace demoseg::tool {

struct DemolishRunOptions {
  std::string out, title;
  bool step_views = true, quiet = false;
};
struct DemolishRun {
  autonomy::DemolitionReport rep;
  autonomy::DemolitionSummary sum;
};

/// Creates OUT/steps and removes an earlier run's step and end files.
void prepareRunFolder(const std::string& out);
/// Runs the loop with the step views and the bar, then writes the run folder. `truth` may be null.
DemolishRun runDemolition(autonomy::DemolitionLoop& loop, const autonomy::GroundTruth* truth,
                          const DemolishRunOptions& o);
/// Prints the summary line; returns the tool's exit code (0 done, 4 stopped short; throws on "error").
int finishDemolition(const DemolishRun& r, const std::string& out);

/// `demoseg demolish --ros` (cmd_demolish_ros.cpp): the loop on youbot::RosRobot, with the simulator's truth
/// from demoseg_sim/truth when a simulator publishes it. Without demoseg::youbot it throws ParameterError
/// saying how to build it.
int demolishOverRos(const std::string& out, std::uint64_t seed, const Eigen::Vector3d& brick, int max_pushes,
                    const DemolishRunOptions& o);

}  // namespace demoseg::tool
