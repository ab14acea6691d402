// demoseg_node: the segmentation-plane propagator as a roscpp node (docs/ros.md).
//
// Threads: roscpp's spinner only stores the newest cloud in a one-slot mailbox (counting the cloud it
// replaces, and gaps in header.seq, as dropped); the main thread takes the newest cloud, looks up its
// odometry and runs the FrameProcessor. A slow frame therefore drops stale clouds instead of queueing them,
// and the drop count is in every status and progress message. The hand-off is demoseg/ros/mailbox.hpp, kept
// free of ROS so that ThreadSanitizer can test it (tests/tsan/tsan_node_mailbox.cpp).
#include <malloc.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include <ros/ros.h>
#include <std_msgs/String.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "demoseg/core/error.hpp"
#include "demoseg/hri/tone.hpp"
#include "demoseg/ros/frame_processor.hpp"
#include "demoseg/ros/mailbox.hpp"
#include "node_params.hpp"

namespace demoseg::ros1 {
namespace {

class Node {
 public:
  Node(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : cfg_(readNodeConfig(pnh)),
        processor_(cfg_.propagator, cfg_.markers, designationOptions()),
        tf_(ros::Duration(cfg_.tf_cache_s)),
        tf_listener_(tf_) {
    labels_pub_ = nh.advertise<sensor_msgs::PointCloud2>("demoseg/labels", 1);
    markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("demoseg/markers", 1);
    status_pub_ = nh.advertise<std_msgs::String>("demoseg/status", 10);
    progress_pub_ = nh.advertise<std_msgs::String>("demoseg/progress", 1, /*latch=*/true);
    designation_pub_ = nh.advertise<std_msgs::String>("demoseg/designation", 20);
    cloud_sub_ = nh.subscribe(cfg_.cloud_topic, 1, &Node::onCloud, this);
    if (!cfg_.camera_from_params) info_sub_ = nh.subscribe(cfg_.camera_info_topic, 1, &Node::onInfo, this);
    if (cfg_.odometry == "topic") odom_sub_ = nh.subscribe(cfg_.odom_topic, 50, &Node::onOdom, this);
    master_timer_ = nh.createWallTimer(ros::WallDuration(cfg_.master_check_s), &Node::checkMaster, this);
    ROS_INFO("demoseg_node: variant %s, clouds on %s, odometry from %s, intrinsics from %s", cfg_.variant.c_str(),
             nh.resolveName(cfg_.cloud_topic).c_str(),
             cfg_.odometry == "tf" ? ("tf " + cfg_.odom_frame + " -> the cloud's frame").c_str()
                                   : nh.resolveName(cfg_.odom_topic).c_str(),
             cfg_.camera_from_params ? "~camera/*" : nh.resolveName(cfg_.camera_info_topic).c_str());
  }

  ~Node() {
    std::error_code ec;
    if (!ack_wav_.empty()) std::filesystem::remove(ack_wav_, ec);
  }

  bool keepFrameBuffers() const { return cfg_.keep_frame_buffers; }

  void run() {
    ros::AsyncSpinner spinner(1);
    spinner.start();
    publishProgress();
    while (ros::ok()) {
      // The timeout is how often ros::ok() is looked at when no clouds come.
      const sensor_msgs::PointCloud2ConstPtr cloud = mailbox_.takeCloud(
          std::chrono::milliseconds(100), [&](std::size_t dropped) { processor_.stats().dropped = dropped; });
      if (!cloud) continue;
      handle(*cloud);
    }
    spinner.stop();
  }

 private:
  // The way-point's acknowledgement: a tone where the robot has a speaker, and always the INFO log and the
  // demoseg/designation event (a headless computer plays nothing and loses nothing).
  DesignationOptions designationOptions() {
    DesignationOptions d = cfg_.designation;
    if (d.enabled && cfg_.ack_sound && hri::audioOutputAvailable()) {
      ack_wav_ = (std::filesystem::temp_directory_path() / ("demoseg_node-ack-" + std::to_string(::getpid()) + ".wav")).string();
      try {
        hri::writeToneWav(ack_wav_);
      } catch (const Error& e) {
        ROS_WARN("demoseg_node: no acknowledgement tone: %s", e.what());
        ack_wav_.clear();
      }
    }
    d.on_waypoint = [this](const hri::Waypoint& w) {
      const bool played = !ack_wav_.empty() && hri::playWavAsync(ack_wav_);
      ROS_INFO("demoseg_node: way-point %d at (%.3f, %.3f, %.3f) m in the camera frame%s", w.index, w.point.x(),
               w.point.y(), w.point.z(), played ? ", acknowledged with a tone" : "");
    };
    return d;
  }

  void onCloud(const sensor_msgs::PointCloud2ConstPtr& msg) { mailbox_.postCloud(msg, msg->header.seq); }
  void onInfo(const sensor_msgs::CameraInfoConstPtr& msg) { mailbox_.setInfo(msg); }
  void onOdom(const nav_msgs::OdometryConstPtr& msg) { mailbox_.postOdom(msg); }

  void checkMaster(const ros::WallTimerEvent&) {
    const bool up = ros::master::check();
    if (!up && master_up_)
      ROS_ERROR("demoseg_node: the ROS master at %s does not answer; connected topics keep flowing, new "
                "subscribers cannot find this node until it is back",
                ros::master::getURI().c_str());
    if (up && !master_up_) ROS_INFO("demoseg_node: the ROS master is back");
    master_up_ = up;
  }

  bool camera(CameraIntrinsics& out, std::string& problem) {
    if (cfg_.camera_from_params) {
      out = cfg_.camera;
      return true;
    }
    const sensor_msgs::CameraInfoConstPtr info = mailbox_.info();
    if (!info) {
      problem = "no sensor_msgs/CameraInfo received on " + cfg_.camera_info_topic +
                " yet, and no ~camera/fx parameter: the intrinsics are unknown";
      return false;
    }
    try {
      out = cameraFromInfo(*info, cfg_.camera.depth_scale);
      return true;
    } catch (const Error& e) {
      problem = e.what();
      return false;
    }
  }

  OdometryLookup odometry(const sensor_msgs::PointCloud2& cloud) {
    const auto& frame = cloud.header.frame_id;
    if (cfg_.odometry == "tf") {
      std::string err;
      tf_.canTransform(cfg_.odom_frame, frame, cloud.header.stamp, ros::Duration(cfg_.tf_timeout_s), &err);
      return lookupOdometry(tf_, cfg_.odom_frame, frame, cloud.header.stamp);
    }
    const nav_msgs::OdometryConstPtr best = mailbox_.nearestOdom(
        [&](const nav_msgs::Odometry& m) { return std::abs((m.header.stamp - cloud.header.stamp).toSec()); });
    OdometryLookup out;
    if (!best) {
      out.problem = "no nav_msgs/Odometry received on " + cfg_.odom_topic + " yet";
      return out;
    }
    const double dt = (best->header.stamp - cloud.header.stamp).toSec();
    if (std::abs(dt) > cfg_.odom_max_dt_s) {
      out.problem = "the nearest odometry message on " + cfg_.odom_topic + " is " + std::to_string(dt) +
                    " s from the cloud (~odom_max_dt_s = " + std::to_string(cfg_.odom_max_dt_s) + ")";
      return out;
    }
    Pose T_child_camera = Pose::Identity();
    if (!best->child_frame_id.empty() && best->child_frame_id != frame) {
      // The camera's mounting on the base: a static transform, the latest one will do.
      const auto mount = lookupOdometry(tf_, best->child_frame_id, frame, ros::Time(0));
      if (!mount.pose) {
        out.problem = "odometry is of '" + best->child_frame_id + "', and " + mount.problem;
        return out;
      }
      T_child_camera = *mount.pose;
    }
    return odometryFromMessage(*best, T_child_camera);
  }

  void handle(const sensor_msgs::PointCloud2& cloud) {
    CameraIntrinsics cam;
    std::string problem;
    FrameOutput out;
    if (!camera(cam, problem)) {
      OdometryLookup none;
      none.problem = problem;
      // Size checks need a camera: judge the cloud against its own grid, then the missing intrinsics.
      cam.width = static_cast<int>(cloud.width);
      cam.height = static_cast<int>(cloud.height);
      out = processor_.process(cloud, cam, none);
    } else {
      out = processor_.process(cloud, cam, odometry(cloud));
    }
    std_msgs::String status;
    status.data = out.status_json;
    status_pub_.publish(status);
    for (const auto& e : out.designation_events) {
      std_msgs::String m;
      m.data = e;
      designation_pub_.publish(m);
    }
    if (out.ok) {
      labels_pub_.publish(out.labels);
      markers_pub_.publish(out.markers);
      if (out.result.status == FrameStatus::Lost)
        ROS_WARN("demoseg_node: frame %zu lost: %s", out.result.index, out.result.message.c_str());
    } else {
      ROS_ERROR("demoseg_node: cloud at t = %.6f s (frame '%s') rejected: %s", cloud.header.stamp.toSec(),
                cloud.header.frame_id.c_str(), out.error.c_str());
    }
    publishProgress();
  }

  void publishProgress() {
    std_msgs::String p;
    p.data = processor_.progressJson();
    progress_pub_.publish(p);
  }

  NodeConfig cfg_;
  std::string ack_wav_;  ///< the tone, when there is audio to play it on (before processor_: it sets it)
  FrameProcessor processor_;
  tf2_ros::Buffer tf_;
  tf2_ros::TransformListener tf_listener_;
  ros::Publisher labels_pub_, markers_pub_, status_pub_, progress_pub_, designation_pub_;
  ros::Subscriber cloud_sub_, info_sub_, odom_sub_;
  ros::WallTimer master_timer_;
  bool master_up_ = true;

  NodeMailbox<sensor_msgs::PointCloud2ConstPtr, sensor_msgs::CameraInfoConstPtr, nav_msgs::OdometryConstPtr> mailbox_;
};

}  // namespace
}  // namespace demoseg::ros1

namespace {

// Every cloud brings a few buffers of about 5 MB (roscpp's message, the PCL cloud, the labels cloud). With
// glibc's default thresholds they go back to the kernel after each frame (unmapped, or trimmed off the heap's
// top), so each frame page-faults and zeroes them again; perf put 42 % of the node's CPU there, which is what
// kept it from 30 Hz. Keeping such blocks in the heap (and not trimming it) lets each frame reuse the last
// frame's memory: on one core, 45 of 45 clouds at 44 % instead of 37 at 89 % (benchmarks/bench_ros_node.cpp,
// docs/ros.md). The cost is a few frames' buffers held after a burst. Called before the first cloud; `~keep_frame_buffers:=false` keeps glibc's defaults.
void keepFrameBuffersInHeap() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "demoseg_node");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  try {
    demoseg::ros1::Node node(nh, pnh);
    if (node.keepFrameBuffers()) keepFrameBuffersInHeap();
    node.run();
  } catch (const demoseg::ParameterError& e) {
    ROS_FATAL("demoseg_node: bad parameter: %s", e.what());
    return 2;
  } catch (const demoseg::Error& e) {
    ROS_FATAL("demoseg_node: %s", e.what());
    return 1;
  }
  return 0;
}
