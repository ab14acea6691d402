#pragma once
// Each subcommand registers itself on the app and sets `run` to the function main() calls when it was chosen.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace demoseg::tool {

using Runner = std::function<int()>;

/// A subcommand this build lacks: it parses anything and fails with `why` (how to get it), so that a user
/// learns what to install instead of "unknown command".
void addUnavailable(CLI::App& app, Runner& run, const std::string& name, const std::string& description,
                    const std::string& why);

void addInfo(CLI::App& app, Runner& run);
void addSegment(CLI::App& app, Runner& run);
void addBench(CLI::App& app, Runner& run);
void addSimulate(CLI::App& app, Runner& run);
void addDiff(CLI::App& app, Runner& run);
void addProgress(CLI::App& app, Runner& run);
/// designate (cmd_designate.cpp, demoseg::hri).
void addDesignate(CLI::App& app, Runner& run);
/// demolish (cmd_demolish.cpp, demoseg::autonomy): the closed loop.
void addDemolish(CLI::App& app, Runner& run);
/// record, export-fakenect (cmd_kinect.cpp; nothing without DEMOSEG_WITH_KINECT).
void addKinect(CLI::App& app, Runner& run);
/// serve (cmd_serve.cpp; without cpp-httplib it says how to get it): the supervisor's 3D page of a run.
void addServe(CLI::App& app, Runner& run);
/// export-rosbag (cmd_rosbag.cpp; without DEMOSEG_WITH_ROS it says how to get it).
void addRosbag(CLI::App& app, Runner& run);

}  // namespace demoseg::tool
