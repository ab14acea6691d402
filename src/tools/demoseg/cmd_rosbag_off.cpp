// Without DEMOSEG_WITH_ROS: `demoseg export-rosbag` exists and says how to get it.
#include "commands.hpp"
#include "demoseg/core/error.hpp"

namespace demoseg::tool {

void addRosbag(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("export-rosbag", "Write a dataset as a ROS 1 bag (needs -DDEMOSEG_WITH_ROS=ON)");
  cmd->allow_extras();
  cmd->callback([&run] {
    run = [] {
      throw ParameterError("export-rosbag: this demoseg was built without ROS 1 (install ROS with "
                           "scripts/install-deps.sh and configure with -DDEMOSEG_WITH_ROS=ON)");
      return 0;
    };
  });
}

}  // namespace demoseg::tool
