// Without DEMOSEG_WITH_ROS: `demoseg export-rosbag` exists and says how to get it.
#include "commands.hpp"

namespace demoseg::tool {

void addRosbag(CLI::App& app, Runner& run) {
  addUnavailable(app, run, "export-rosbag", "Write a dataset as a ROS 1 bag (needs -DDEMOSEG_WITH_ROS=ON)",
                 "export-rosbag: this demoseg was built without ROS 1 (install ROS with scripts/install-deps.sh and "
                 "configure with -DDEMOSEG_WITH_ROS=ON)");
}

}  // namespace demoseg::tool
