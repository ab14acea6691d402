#include "demoseg/ros/frame_processor.hpp"

#include <cmath>

#include <nlohmann/json.hpp>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl_conversions/pcl_conversions.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>

#include "demoseg/core/error.hpp"
#include "demoseg/hri/designation_json.hpp"
#include "demoseg/ros/depth_cloud.hpp"
#include "demoseg/segmentation/result_json.hpp"

namespace demoseg::ros1 {
namespace {

double stampSeconds(const std_msgs::Header& h) { return h.stamp.toSec(); }

const sensor_msgs::PointField* field(const sensor_msgs::PointCloud2& c, const std::string& name) {
  for (const auto& f : c.fields)
    if (f.name == name) return &f;
  return nullptr;
}

geometry_msgs::Point point(const Eigen::Vector3d& v) {
  geometry_msgs::Point p;
  p.x = v.x();
  p.y = v.y();
  p.z = v.z();
  return p;
}

geometry_msgs::Quaternion quaternion(const Eigen::Quaterniond& q) {
  geometry_msgs::Quaternion m;
  m.x = q.x();
  m.y = q.y();
  m.z = q.z();
  m.w = q.w();
  return m;
}

std_msgs::ColorRGBA rgba(float r, float g, float b, float a) {
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = a;
  return c;
}

nlohmann::json vec(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

hri::DesignatedPrimitive transformed(hri::DesignatedPrimitive p, const Pose& T_B_A) {
  p.plane = p.plane.transformed(T_B_A);
  for (auto& q : p.points) q = T_B_A * q;
  return p;
}

}  // namespace

std::string checkPose(const Pose& T) {
  if (!T.matrix().allFinite()) return "the pose has non-finite values";
  const Eigen::Matrix3d R = T.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0)
    return "the pose's rotation is not orthonormal";
  return "";
}

Pose toPose(const geometry_msgs::Transform& t, const std::string& where) {
  return poseFromTum({t.translation.x, t.translation.y, t.translation.z, t.rotation.x, t.rotation.y, t.rotation.z,
                      t.rotation.w},
                     where);
}

Pose toPose(const geometry_msgs::Pose& p, const std::string& where) {
  return poseFromTum({p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y, p.orientation.z,
                      p.orientation.w},
                     where);
}

geometry_msgs::Transform toTransform(const Pose& T) {
  const auto v = poseToTum(T);
  geometry_msgs::Transform t;
  t.translation.x = v[0];
  t.translation.y = v[1];
  t.translation.z = v[2];
  t.rotation.x = v[3];
  t.rotation.y = v[4];
  t.rotation.z = v[5];
  t.rotation.w = v[6];
  return t;
}

OdometryLookup lookupOdometry(const tf2::BufferCore& tf, const std::string& odom_frame,
                              const std::string& camera_frame, const ::ros::Time& stamp) {
  OdometryLookup out;
  if (camera_frame.empty()) {
    out.problem = "the cloud has no frame_id, so no transform from '" + odom_frame + "' can be looked up";
    return out;
  }
  try {
    const auto ts = tf.lookupTransform(odom_frame, camera_frame, stamp);
    out.pose = toPose(ts.transform, "tf " + odom_frame + " -> " + camera_frame);
  } catch (const tf2::TransformException& e) {
    out.problem = "no transform " + odom_frame + " -> " + camera_frame + " at t = " + std::to_string(stamp.toSec()) +
                  " s: " + e.what();
  } catch (const ParameterError& e) {
    out.problem = e.what();
  }
  return out;
}

OdometryLookup odometryFromMessage(const nav_msgs::Odometry& odom, const Pose& T_child_camera) {
  OdometryLookup out;
  try {
    const Pose T = toPose(odom.pose.pose, "nav_msgs/Odometry (" + odom.header.frame_id + " -> " +
                                              odom.child_frame_id + ", t = " +
                                              std::to_string(stampSeconds(odom.header)) + " s)");
    out.pose = T * T_child_camera;
  } catch (const ParameterError& e) {
    out.problem = e.what();
  }
  return out;
}

CameraIntrinsics cameraFromInfo(const sensor_msgs::CameraInfo& info, double depth_scale) {
  CameraIntrinsics c;
  c.width = static_cast<int>(info.width);
  c.height = static_cast<int>(info.height);
  c.fx = info.K[0];
  c.fy = info.K[4];
  c.cx = info.K[2];
  c.cy = info.K[5];
  c.depth_scale = depth_scale;
  c.validate("sensor_msgs/CameraInfo (frame '" + info.header.frame_id + "')");
  return c;
}

sensor_msgs::CameraInfo cameraInfo(const CameraIntrinsics& camera) {
  sensor_msgs::CameraInfo info;
  info.width = static_cast<std::uint32_t>(camera.width);
  info.height = static_cast<std::uint32_t>(camera.height);
  info.distortion_model = "plumb_bob";
  info.D = {0, 0, 0, 0, 0};
  info.K = {camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {camera.fx, 0, camera.cx, 0, 0, camera.fy, camera.cy, 0, 0, 0, 1, 0};
  return info;
}

std::string checkCloud(const sensor_msgs::PointCloud2& c, const CameraIntrinsics& camera) {
  if (c.height <= 1)
    return "the cloud is not organized (height " + std::to_string(c.height) + ", width " + std::to_string(c.width) +
           "): demoseg needs the sensor's pixel grid (an organized cloud, e.g. depth_registered/points)";
  if (static_cast<int>(c.width) != camera.width || static_cast<int>(c.height) != camera.height)
    return "the cloud is " + std::to_string(c.width) + "x" + std::to_string(c.height) + ", the camera " +
           std::to_string(camera.width) + "x" + std::to_string(camera.height);
  for (const char* name : {"x", "y", "z"}) {
    const auto* f = field(c, name);
    if (!f) return std::string("the cloud has no '") + name + "' field";
    if (f->datatype != sensor_msgs::PointField::FLOAT32 || f->count != 1)
      return std::string("the cloud's '") + name + "' field is not one float32";
    if (f->offset + 4 > c.point_step) return std::string("the cloud's '") + name + "' field lies past point_step";
  }
  if (static_cast<std::uint64_t>(c.point_step) * c.width > c.row_step)
    return "the cloud's row_step " + std::to_string(c.row_step) + " is shorter than width x point_step";
  if (c.data.size() != static_cast<std::uint64_t>(c.row_step) * c.height)
    return "the cloud has " + std::to_string(c.data.size()) + " data bytes, its header says " +
           std::to_string(static_cast<std::uint64_t>(c.row_step) * c.height);
  if (c.is_bigendian) return "the cloud is big-endian";
  return "";
}

sensor_msgs::PointCloud2 labelsCloud(const sensor_msgs::PointCloud2& input, const LabelImage& labels) {
  sensor_msgs::PointCloud2 out;
  out.header = input.header;
  sensor_msgs::PointCloud2Modifier mod(out);
  mod.setPointCloud2Fields(4, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32, "z", 1,
                           sensor_msgs::PointField::FLOAT32, "label", 1, sensor_msgs::PointField::UINT32);
  out.height = input.height;
  out.width = input.width;
  mod.resize(static_cast<std::size_t>(input.width) * input.height);
  out.height = input.height;  // resize() makes the cloud one row; keep the grid
  out.width = input.width;
  out.row_step = out.point_step * out.width;
  out.is_dense = false;
  sensor_msgs::PointCloud2ConstIterator<float> in_x(input, "x"), in_y(input, "y"), in_z(input, "z");
  sensor_msgs::PointCloud2Iterator<float> x(out, "x"), y(out, "y"), z(out, "z");
  sensor_msgs::PointCloud2Iterator<std::uint32_t> l(out, "label");
  const std::size_t n = static_cast<std::size_t>(input.width) * input.height;
  for (std::size_t i = 0; i < n; ++i, ++in_x, ++in_y, ++in_z, ++x, ++y, ++z, ++l) {
    *x = *in_x;
    *y = *in_y;
    *z = *in_z;
    *l = i < labels.data.size() ? labels.data[i] : 0u;
  }
  return out;
}

visualization_msgs::MarkerArray makeMarkers(const std_msgs::Header& header, const FrameResult& r,
                                            const MarkerParams& params) {
  visualization_msgs::MarkerArray a;
  visualization_msgs::Marker clear;
  clear.header = header;
  clear.ns = params.ns;
  clear.action = visualization_msgs::Marker::DELETEALL;
  a.markers.push_back(clear);

  auto base = [&](int id, int type) {
    visualization_msgs::Marker m;
    m.header = header;
    m.ns = params.ns;
    m.id = id;
    m.type = type;
    m.action = visualization_msgs::Marker::ADD;
    return m;
  };
  // The plane: a thin box whose local z is the plane's normal, centred on the camera's foot on the plane.
  auto plane = base(0, visualization_msgs::Marker::CUBE);
  const Eigen::Vector3d n = r.plane.normal();
  plane.pose.position = point(r.plane.project(Eigen::Vector3d::Zero()));
  plane.pose.orientation = quaternion(Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), n));
  plane.scale.x = plane.scale.y = params.plane_size_m;
  plane.scale.z = params.plane_thickness_m;
  plane.color = rgba(0.2f, 0.4f, 1.0f, 0.35f);
  a.markers.push_back(plane);

  int id = 1;
  for (const auto& o : r.obstacles) {
    if (o.type == Obstacle::Type::Cylinder) {
      auto m = base(id++, visualization_msgs::Marker::CYLINDER);  // rviz's cylinder axis is its local z
      m.pose.position = point(o.cylinder.point);
      m.pose.orientation = quaternion(Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), o.cylinder.direction));
      m.scale.x = m.scale.y = 2.0 * o.cylinder.radius;
      m.scale.z = o.cylinder.length;
      m.color = rgba(1.0f, 0.85f, 0.0f, 0.9f);
      a.markers.push_back(m);
    } else {
      auto m = base(id++, visualization_msgs::Marker::CUBE);
      Eigen::Matrix3d R = o.box.axes;
      if (R.determinant() < 0) R.col(2) = -R.col(2);
      m.pose.position = point(o.box.center);
      m.pose.orientation = quaternion(Eigen::Quaterniond(R).normalized());
      m.scale.x = std::max(2.0 * o.box.half_extents.x(), 1e-3);
      m.scale.y = std::max(2.0 * o.box.half_extents.y(), 1e-3);
      m.scale.z = std::max(2.0 * o.box.half_extents.z(), 1e-3);
      m.color = rgba(1.0f, 0.1f, 0.1f, 0.6f);
      a.markers.push_back(m);
    }
  }
  return a;
}

void appendDesignatedMarkers(visualization_msgs::MarkerArray& a, const std_msgs::Header& header,
                             const Designated& designated, const Pose& T_camera_odom, const MarkerParams& params) {
  int id = 0;
  auto base = [&](int type) {
    visualization_msgs::Marker m;
    m.header = header;
    m.ns = params.ns + "/designated";
    m.id = id++;
    m.type = type;
    m.action = visualization_msgs::Marker::ADD;
    m.pose.orientation.w = 1.0;  // rviz refuses an all-zero quaternion, also for point lists
    return m;
  };
  for (const auto& p : designated.primitives) {
    if (p.kind == hri::PrimitiveKind::WalledInTube) {
      for (std::size_t i = 0; i + 1 < p.points.size(); ++i) {
        const Eigen::Vector3d u = T_camera_odom * p.points[i], v = T_camera_odom * p.points[i + 1];
        auto m = base(visualization_msgs::Marker::CYLINDER);
        m.pose.position = point(0.5 * (u + v));
        m.pose.orientation = quaternion(Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), v - u));
        m.scale.x = m.scale.y = 2.0 * p.radius_m;
        m.scale.z = (v - u).norm();
        m.color = rgba(1.0f, 0.45f, 0.0f, 0.9f);
        a.markers.push_back(m);
      }
    } else {
      auto m = base(visualization_msgs::Marker::LINE_STRIP);
      for (const auto& q : p.points) m.points.push_back(point(T_camera_odom * q));
      if (!p.points.empty()) m.points.push_back(point(T_camera_odom * p.points.front()));
      m.scale.x = 0.01;  // line width
      m.color = rgba(1.0f, 0.0f, 1.0f, 0.9f);
      a.markers.push_back(m);
    }
  }
  if (!designated.waypoints.empty()) {
    auto m = base(visualization_msgs::Marker::SPHERE_LIST);
    for (const auto& w : designated.waypoints) m.points.push_back(point(T_camera_odom * w));
    m.scale.x = m.scale.y = m.scale.z = 0.02;
    m.color = rgba(0.1f, 1.0f, 0.1f, 1.0f);
    a.markers.push_back(m);
  }
}

FrameProcessor::FrameProcessor(PropagatorParams params, MarkerParams markers, DesignationOptions designation)
    : prop_(std::move(params)), marker_params_(std::move(markers)), designation_(std::move(designation)) {
  if (designation_.enabled) designation_.params.validate();
}

FrameProcessor::~FrameProcessor() = default;

std::string FrameProcessor::designate(const sensor_msgs::PointCloud2& cloud, const CameraIntrinsics& camera,
                                      const Pose& T_odom_camera, FrameOutput& out) {
  nlohmann::json j;
  if (!field(cloud, "rgb")) {
    j["status"] = "no_rgb";  // a depth-only cloud: nothing to track the spot in
    return j.dump();
  }
  if (!designator_)
    designator_ = std::make_unique<hri::Designator>(camera, designation_.params, designation_.on_waypoint);
  RgbImage rgb;
  const DepthImage depth = cloudDepth(cloud, camera, &rgb);
  const auto f = designator_->process(static_cast<int>(stats_.received - 1), stampSeconds(cloud.header), rgb, depth);
  j["status"] = hri::toString(f.spot.status);
  if (f.spot.ok())
    j["spot"] = {{"pixel", {f.spot.pixel.x(), f.spot.pixel.y()}}, {"point", vec(f.spot.point)}};
  else
    j["spot"] = nullptr;
  auto event = [&](const char* kind) {
    nlohmann::json e;
    e["event"] = kind;
    e["input"] = stats_.received - 1;
    e["stamp"] = stampSeconds(cloud.header);
    e["frame_id"] = cloud.header.frame_id;
    return e;
  };
  if (f.waypoint) {
    designated_.waypoints.push_back(T_odom_camera * f.waypoint->point);
    auto e = event("waypoint");
    e["waypoint"] = nlohmann::json::parse(hri::waypointToJson(*f.waypoint));  // camera frame
    e["point_odom"] = vec(designated_.waypoints.back());
    out.designation_events.push_back(e.dump());
  }
  for (const auto& seq : f.sequences) {
    auto e = event(seq.primitive ? "primitive" : "rejected");
    e["status"] = hri::toString(seq.status);
    e["message"] = seq.message;
    e["time"] = seq.time_s;
    nlohmann::json ids = nlohmann::json::array();
    for (const auto& w : seq.waypoints) ids.push_back(w.index);
    e["waypoints"] = ids;
    if (seq.primitive) {
      designated_.primitives.push_back(transformed(*seq.primitive, T_odom_camera));
      e["primitive"] = nlohmann::json::parse(hri::primitiveToJson(*seq.primitive));
      e["primitive_odom"] = nlohmann::json::parse(hri::primitiveToJson(designated_.primitives.back()));
    }
    out.designation_events.push_back(e.dump());
  }
  j["waypoints"] = designated_.waypoints.size();
  j["primitives"] = designated_.primitives.size();
  return j.dump();
}

FrameOutput FrameProcessor::reject(const sensor_msgs::PointCloud2& cloud, const std::string& why) {
  ++stats_.rejected;
  last_status_ = "error";
  FrameOutput out;
  out.ok = false;
  out.error = why;
  nlohmann::json j;
  j["status"] = "error";
  j["message"] = why;
  j["input"] = stats_.received - 1;
  j["stamp"] = stampSeconds(cloud.header);
  j["frame_id"] = cloud.header.frame_id;
  j["dropped"] = stats_.dropped;
  out.status_json = j.dump();
  return out;
}

FrameOutput FrameProcessor::process(const sensor_msgs::PointCloud2& cloud, const CameraIntrinsics& camera,
                                    const OdometryLookup& odometry) {
  ++stats_.received;
  if (const auto why = checkCloud(cloud, camera); !why.empty()) return reject(cloud, why);
  if (!odometry.pose) return reject(cloud, odometry.problem.empty() ? "no odometry" : odometry.problem);
  if (const auto why = checkPose(*odometry.pose); !why.empty()) return reject(cloud, "odometry: " + why);

  pcl::PointCloud<pcl::PointXYZ> pc;
  pcl::fromROSMsg(cloud, pc);
  FrameOutput out;
  try {
    out.result = prop_.process(pc, camera, *odometry.pose, stampSeconds(cloud.header));
  } catch (const DataError& e) {
    // Only a first frame throws (no wall to start from); the next cloud must be a first frame again.
    prop_.reset();
    return reject(cloud, e.what());
  }
  out.ok = true;
  ++stats_.processed;
  stats_.lost += out.result.status == FrameStatus::Lost;
  stats_.total_ms += out.result.time_ms;
  last_status_ = toString(out.result.status);
  out.labels = labelsCloud(cloud, out.result.labels);
  out.markers = makeMarkers(cloud.header, out.result, marker_params_);
  auto j = nlohmann::json::parse(frameToJson(out.result));
  if (out.result.index == 0) T_odom_camera0_ = *odometry.pose;
  if (designation_.enabled) {
    // A lost frame has no pose of its own: designation skips it (a gap in the spot's track), and the markers
    // fall back to the raw odometry.
    const bool lost = out.result.status == FrameStatus::Lost;
    const Pose T_odom_camera = lost ? *odometry.pose : T_odom_camera0_ * out.result.pose;
    if (lost)
      j["designation"] = {{"status", "skipped"}, {"message", "the frame is lost, so its pose is unknown"}};
    else
      j["designation"] = nlohmann::json::parse(designate(cloud, camera, T_odom_camera, out));
    appendDesignatedMarkers(out.markers, cloud.header, designated_, T_odom_camera.inverse(), marker_params_);
  }
  j["input"] = stats_.received - 1;
  j["stamp"] = stampSeconds(cloud.header);
  j["frame_id"] = cloud.header.frame_id;
  j["dropped"] = stats_.dropped;
  out.status_json = j.dump();
  return out;
}

std::string FrameProcessor::progressJson() const {
  nlohmann::json j;
  j["received"] = stats_.received;
  j["processed"] = stats_.processed;
  j["rejected"] = stats_.rejected;
  j["lost"] = stats_.lost;
  j["dropped"] = stats_.dropped;
  j["mean_ms"] = stats_.processed ? stats_.total_ms / static_cast<double>(stats_.processed) : 0.0;
  j["last_status"] = last_status_;
  return j.dump();
}

}  // namespace demoseg::ros1
