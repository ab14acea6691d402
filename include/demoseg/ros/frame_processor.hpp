#pragma once
// The ROS 1 side of demoseg_node without the node: one organized sensor_msgs/PointCloud2 and its odometry in,
// the node's output messages out (labels cloud, markers, the status JSON), through the library's Propagator.
// Keeping it free of a NodeHandle lets the rosbag test drive exactly the code the node runs without a
// master, and keeps the roscpp wrapper (node.cpp) down to subscriptions, tf and threading.
//
// Part of demoseg::ros (optional, DEMOSEG_WITH_ROS): this header includes ROS message headers, so nothing in
// the core includes it. Namespace ros1, not ros: inside demoseg::ros every `ros::Time` would resolve to it.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <geometry_msgs/Transform.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/PointCloud2.h>
#include <visualization_msgs/MarkerArray.h>

#include "demoseg/core/types.hpp"
#include "demoseg/hri/designator.hpp"
#include "demoseg/segmentation/propagator.hpp"

namespace tf2 {
class BufferCore;
}

namespace demoseg::ros1 {

/// What the node was given for one cloud, with what it found wrong (an empty `problem`: all is well).
struct OdometryLookup {
  std::optional<Pose> pose;  ///< camera-to-odom
  std::string problem;       ///< why there is no pose: no transform, a stale or NaN odometry message
};

/// A finite pose with an orthonormal rotation, or a message saying which value is bad ("" when good).
std::string checkPose(const Pose& T);
/// geometry_msgs/Transform as a Pose; the quaternion is checked as the dataset reader checks its lines
/// (finite, norm within 0.01 of 1, then normalized). Throws ParameterError naming `where` otherwise.
Pose toPose(const geometry_msgs::Transform& t, const std::string& where);
Pose toPose(const geometry_msgs::Pose& p, const std::string& where);
geometry_msgs::Transform toTransform(const Pose& T);

/// The camera-to-`odom_frame` pose at `stamp` from a tf buffer (tf2 rejects NaN transforms when they are
/// set, so a NaN pose shows up here as a missing transform). Never throws.
OdometryLookup lookupOdometry(const tf2::BufferCore& tf, const std::string& odom_frame,
                              const std::string& camera_frame, const ::ros::Time& stamp);
/// The pose of the camera from a nav_msgs/Odometry message (its pose is that of `child_frame_id` in
/// `header.frame_id`) and the fixed `T_child_camera`. A NaN or non-unit quaternion is a problem, not a pose.
OdometryLookup odometryFromMessage(const nav_msgs::Odometry& odom, const Pose& T_child_camera);

/// Intrinsics from a CameraInfo's K (fx, fy, cx, cy) and size. Throws ParameterError on zero focal lengths.
CameraIntrinsics cameraFromInfo(const sensor_msgs::CameraInfo& info, double depth_scale = 5000.0);
sensor_msgs::CameraInfo cameraInfo(const CameraIntrinsics& camera);

/// The node's output for one cloud.
struct FrameOutput {
  bool ok = false;    ///< false: the input was rejected (error says why) and the propagator did not see it
  std::string error;
  FrameResult result;                          ///< valid when ok
  sensor_msgs::PointCloud2 labels;             ///< x, y, z, label (uint32, dataset codes), organized; when ok
  visualization_msgs::MarkerArray markers;     ///< plane, primitives, designated obstacles (DELETEALL first)
  std::string status_json;                     ///< always: the tool's per-frame JSON, or an "error" record
  /// demoseg/designation: one JSON record per way-point formed and per sequence ended in this frame.
  std::vector<std::string> designation_events;
};

struct ProcessorStats {
  std::size_t received = 0;   ///< clouds given to process()
  std::size_t processed = 0;  ///< that reached the propagator
  std::size_t rejected = 0;   ///< bad input (not organized, no odometry, wrong size ...)
  std::size_t lost = 0;       ///< registration lost (a status of the propagator, not an error)
  std::size_t dropped = 0;    ///< stale clouds the node skipped to keep up (set by the node)
  double total_ms = 0.0;      ///< propagator time over the processed clouds
};

struct MarkerParams {
  double plane_size_m = 1.5;       ///< side of the square drawn for the segmentation plane
  double plane_thickness_m = 0.002;
  std::string ns = "demoseg";
};

/// Laser designation in the node (paper Sect. 5, docs/hri.md): the hri::Designator runs on the RGB and depth
/// of every segmented cloud that has an `rgb` field. Its way-points and primitives are kept in the odometry
/// frame (through the propagator's pose, so a propagator reset does not move them) and drawn in every later
/// cloud's frame. As in the paper the robot stands still while the supervisor points: the spot tracker and
/// the dwell work in the current camera frame.
struct DesignationOptions {
  bool enabled = true;
  hri::DesignatorParams params;
  std::function<void(const hri::Waypoint&)> on_waypoint;  ///< the acknowledgement (e.g. a tone)
};

/// A designated primitive or way-point, in the odometry frame.
struct Designated {
  std::vector<hri::DesignatedPrimitive> primitives;
  std::vector<Eigen::Vector3d> waypoints;
};

class FrameProcessor {
 public:
  explicit FrameProcessor(PropagatorParams params = variantParams("odom-refined"), MarkerParams markers = {},
                          DesignationOptions designation = {});
  ~FrameProcessor();

  /// One cloud: checks it (organized, the camera's size, float32 x/y/z) and the odometry, then runs the
  /// propagator. Never throws for bad input: the output says what was wrong and the propagator's state is
  /// untouched (a first frame without a wall plane resets it, so the next cloud is a first frame again).
  FrameOutput process(const sensor_msgs::PointCloud2& cloud, const CameraIntrinsics& camera,
                      const OdometryLookup& odometry);

  ProcessorStats& stats() { return stats_; }
  const ProcessorStats& stats() const { return stats_; }
  /// demoseg/progress: the counters above and the last status, as JSON.
  std::string progressJson() const;
  const Propagator& propagator() const { return prop_; }
  /// Everything designated so far, in the odometry frame.
  const Designated& designated() const { return designated_; }

 private:
  FrameOutput reject(const sensor_msgs::PointCloud2& cloud, const std::string& why);
  /// Runs the designator on a segmented cloud; returns the status JSON's "designation" member.
  std::string designate(const sensor_msgs::PointCloud2& cloud, const CameraIntrinsics& camera,
                        const Pose& T_odom_camera, FrameOutput& out);
  Propagator prop_;
  MarkerParams marker_params_;
  DesignationOptions designation_;
  std::unique_ptr<hri::Designator> designator_;  ///< made on the first cloud (it needs the camera)
  Designated designated_;
  Pose T_odom_camera0_ = Pose::Identity();  ///< odometry of the propagator's frame 0
  ProcessorStats stats_;
  std::string last_status_ = "none";
};

/// Why a cloud cannot be segmented ("" when it can): not organized, another size than the camera's, no
/// float32 x/y/z fields, or a data size that disagrees with its header.
std::string checkCloud(const sensor_msgs::PointCloud2& cloud, const CameraIntrinsics& camera);

/// The labels cloud: the input's x, y, z and each pixel's label, same header and grid.
sensor_msgs::PointCloud2 labelsCloud(const sensor_msgs::PointCloud2& input, const LabelImage& labels);
/// Markers in the cloud's frame: the plane (a thin square centred on the camera's foot on it), a cylinder per
/// fitted tube, a box per other obstacle.
visualization_msgs::MarkerArray makeMarkers(const std_msgs::Header& header, const FrameResult& r,
                                            const MarkerParams& params);
/// Appends the designated obstacles (given in the odometry frame) in the cloud's frame, namespace
/// `params.ns + "/designated"`: a cylinder per walled-in tube segment, a closed line per no-go region, a
/// sphere per way-point.
void appendDesignatedMarkers(visualization_msgs::MarkerArray& a, const std_msgs::Header& header,
                             const Designated& designated, const Pose& T_camera_odom, const MarkerParams& params);

}  // namespace demoseg::ros1
