// `demoseg export-rosbag DATASET --out FILE.bag` (issue 10, docs/ros.md): a dataset as the bag a Kinect on the
// robot would have recorded (clouds, CameraInfo, tf from odometry), for demoseg_node, rosbag play and rviz.
// Built with DEMOSEG_WITH_ROS only (cmd_rosbag_off.cpp otherwise).
#include <iostream>

#include "commands.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/ros/rosbag_export.hpp"

namespace demoseg::tool {

void addRosbag(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("export-rosbag", "Write a dataset as a ROS 1 bag (organized clouds, CameraInfo, tf)");
  struct Options {
    std::string dataset, out;
    ros1::RosbagExportOptions bag;
    bool no_rgb = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("dataset", o->dataset, "dataset folder")->required();
  cmd->add_option("--out", o->out, "bag file to write")->required();
  cmd->add_option("--cloud-topic", o->bag.cloud_topic, "sensor_msgs/PointCloud2 topic (default camera/depth_registered/points)");
  cmd->add_option("--camera-frame", o->bag.camera_frame, "the clouds' frame_id (default camera_depth_optical_frame)");
  cmd->add_option("--odom-frame", o->bag.odom_frame, "parent frame of the odometry on /tf (default odom)");
  cmd->add_option("--compression", o->bag.compression, "none, lz4 or bz2 (default lz4)")
      ->check(CLI::IsMember({"none", "lz4", "bz2"}));
  cmd->add_option("--first", o->bag.first, "first frame to write");
  cmd->add_option("--frames", o->bag.frames, "write only N frames")->check(CLI::PositiveNumber);
  cmd->add_flag("--no-rgb", o->no_rgb, "x, y, z only, even when the dataset has RGB");
  cmd->callback([&run, o] {
    run = [o] {
      o->bag.rgb = !o->no_rgb;
      const auto ds = io::Dataset::open(o->dataset);
      o->bag.camera_info_topic = o->bag.cloud_topic.substr(0, o->bag.cloud_topic.rfind('/') + 1) + "camera_info";
      const auto r = ros1::exportRosbag(ds, o->out, o->bag);
      std::cout << "export-rosbag: " << r.frames << " frames of " << o->dataset << " to " << o->out << " ("
                << r.bytes / 1e6 << " MB; " << o->bag.cloud_topic << ", " << o->bag.camera_info_topic << ", /tf "
                << o->bag.odom_frame << " -> " << o->bag.camera_frame << ")\n";
      return 0;
    };
  });
}

}  // namespace demoseg::tool
