#pragma once
// demoseg_node's parameters: every PropagatorParams field under the node's private namespace, defaulting to
// the library's values for the chosen ~variant, and the node's own topics and frames.
#include <string>

#include <ros/node_handle.h>

#include "demoseg/core/types.hpp"
#include "demoseg/ros/frame_processor.hpp"
#include "demoseg/segmentation/propagator.hpp"

namespace demoseg::ros1 {

struct NodeConfig {
  std::string variant = "odom-refined";
  PropagatorParams propagator;
  MarkerParams markers;
  std::string cloud_topic = "camera/depth_registered/points";
  std::string camera_info_topic = "camera/depth_registered/camera_info";
  std::string odometry = "tf";        ///< "tf" (odom_frame -> the cloud's frame) or "topic" (nav_msgs/Odometry)
  std::string odom_topic = "odom";
  std::string odom_frame = "odom";
  double tf_timeout_s = 0.1;          ///< wait this long for the cloud's transform before rejecting it
  double tf_cache_s = 10.0;           ///< tf history kept (tf2's default); longer for sparse frames played fast
  double odom_max_dt_s = 0.05;        ///< topic mode: the nearest odometry message must be this close in time
  bool camera_from_params = false;    ///< true when ~camera/fx is set: intrinsics from ~camera/*, not CameraInfo
  CameraIntrinsics camera;
  double master_check_s = 1.0;        ///< how often the node checks that the master is still there
  DesignationOptions designation;    ///< ~designation/* (the acknowledgement is the node's)
  bool ack_sound = true;              ///< ~designation/ack_sound: play a tone per way-point where audio exists
  bool keep_frame_buffers = true;     ///< keep the ~5 MB per-cloud buffers in the heap (node_main.cpp says why)
};

/// Reads the private parameters (`pnh` = "~"), writes the effective values back (so `rosparam get` shows the
/// defaults in use), and throws ParameterError naming the parameter for a value out of its domain.
NodeConfig readNodeConfig(ros::NodeHandle& pnh);

}  // namespace demoseg::ros1
