// `demoseg demolish --ros` (issue 10, item 3; docs/ros.md): the closed loop of demoseg::autonomy over ROS 1,
// on youbot::RosRobot. The ROS graph is the environment's (ROS_MASTER_URI, ROS_IP); this process is the node
// demoseg_demolish. When a simulator publishes demoseg_sim/truth (demoseg_sim_youbot), its ground truth is
// logged beside the loop's own figures, as in the simulator's run; a real robot has none, and the summary
// then carries the loop's estimates only.
#include <cstdio>

#include <ros/ros.h>

#include "commands.hpp"
#include "demolish_run.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/youbot/ros_robot.hpp"

namespace demoseg::tool {

int demolishOverRos(const std::string& out, std::uint64_t seed, const Eigen::Vector3d& brick, int max_pushes,
                    const DemolishRunOptions& o) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // ROS logs and ours interleave in order in a log file
  ros::M_string remappings;
  // roscpp's SIGINT handler: Ctrl-C ends ros::ok(), and RosRobot then stops the base and throws.
  ros::init(remappings, "demoseg_demolish");
  if (!ros::master::check())
    throw DeviceError("--ros: no ROS master at " + ros::master::getURI() + " (set ROS_MASTER_URI, start roscore)");
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(2);  // callbacks run while the loop computes
  spinner.start();
  youbot::RosSimTruth truth(nh);
  const youbot::RosRobotParams rp;
  const robot::YoubotParams yp;
  youbot::RosRobot robot(nh, rp, yp);
  // The simulator's truth is for the log: wait briefly for it, and run without it on a real robot.
  const bool sim = truth.waitNewerThan(0.0, 2.0);
  if (sim) {
    robot.onMotionDone([&truth](double t) {
      if (!truth.waitNewerThan(t, 2.0)) ROS_WARN("demolish: no ground truth from the simulator after the motion");
    });
  }
  if (!o.quiet)
    std::printf("demolish: over ROS (master %s)%s\n", ros::master::getURI().c_str(),
                sim ? ", with the simulator's ground truth from demoseg_sim/truth" : ", no ground truth (a real robot)");
  autonomy::DemolitionParams dp;
  dp.brick_size_m = brick;
  dp.seed = seed;
  dp.max_pushes = max_pushes;
  autonomy::DemolitionLoop loop(robot, dp, sim ? &truth : nullptr);
  prepareRunFolder(out);
  const DemolishRun r = runDemolition(loop, sim ? &truth : nullptr, o);
  const youbot::RosRobot::Stats st = robot.stats();
  std::printf("demolish: ROS robot: %d snapshots (%.1f s waiting for clouds), %d base moves (%.1f s), %d arm motions "
              "(%.1f s, %d position commands, %d blocked)\n",
              st.snapshots, st.snapshot_wait_s, st.base_moves, st.base_s, st.arm_motions, st.arm_s, st.arm_commands,
              st.blocked);
  const int rc = finishDemolition(r, out);
  spinner.stop();
  ros::shutdown();
  return rc;
}

}  // namespace demoseg::tool
