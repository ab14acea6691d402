#include "demoseg/sim/faults.hpp"

#include <algorithm>
#include <cmath>

#include "demoseg/core/error.hpp"
#include "demoseg/sim/geometry.hpp"
#include "demoseg/sim/random.hpp"

namespace demoseg::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;
// Purposes of the injector's random streams (Rng::stream), apart from the simulator's own.
enum Stream : std::uint64_t { kBurstStream = 0xFA01, kPersonStream = 0xFA02 };

Eigen::Vector3d pixelRay(const CameraIntrinsics& c, double u, double v) {
  return Eigen::Vector3d((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0);
}

// Elliptical patches at random places until they cover `fraction` of the image; returns the covered fraction.
double applyBurst(const Fault& f, std::size_t k, DepthImage& depth, LabelImage& labels) {
  Rng rng = Rng::stream(f.seed, kBurstStream, k);
  const int W = depth.width, H = depth.height;
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(W) * H, 0);
  const double target = std::clamp(f.fraction, 0.0, 1.0) * W * H;
  std::size_t covered = 0;
  const int blobs = std::max(1, f.blobs);
  double area = target / blobs;  // overlaps leave the first round short: later blobs fill in, smaller
  for (int round = 0; round < 64 && covered < target; ++round) {
    const double aspect = rng.uniform(0.5, 2.0);
    const double a = std::sqrt(area * aspect / M_PI), b = std::sqrt(area / aspect / M_PI);
    const double cu = rng.uniform(0, W), cv = rng.uniform(0, H);
    for (int v = std::max(0, static_cast<int>(cv - b)); v <= std::min(H - 1, static_cast<int>(cv + b)); ++v)
      for (int u = std::max(0, static_cast<int>(cu - a)); u <= std::min(W - 1, static_cast<int>(cu + a)); ++u) {
        const double x = (u - cu) / a, y = (v - cv) / b;
        auto& m = mask[static_cast<std::size_t>(v) * W + u];
        if (x * x + y * y <= 1.0 && !m && covered < target) {
          m = 1;
          ++covered;
        }
      }
    if (round + 1 >= blobs) area = std::max((target - covered) / 2.0, 50.0);
  }
  for (std::size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) {
      depth.data[i] = 0;
      labels.data[i] = kNoReading;
    }
  return static_cast<double>(covered) / (static_cast<double>(W) * H);
}

// A noisy, quantized Kinect reading of a surface at depth z (the simulator's disparity model); 0 = none.
std::uint16_t kinectReading(double z, const KinectParams& kp, Rng& rng) {
  if (z < kp.min_range_m || z > kp.max_range_m) return 0;
  const double fb = kp.camera.fx * kp.baseline_m;
  double d = fb / z + kp.disparityNoisePx() * rng.normal();
  if (kp.disparity_step_px > 0) d = std::round(d / kp.disparity_step_px) * kp.disparity_step_px;
  if (d <= 0) return 0;
  const double raw = std::round(fb / d * kp.camera.depth_scale);
  return raw < 1 || raw > 65535 ? 0 : static_cast<std::uint16_t>(raw);
}

// Renders the legs into the frame (z-buffered against what the sensor saw), with their projector shadow on
// the background and the dropouts at their silhouette; returns the fraction of the image they cover.
double applyPerson(const Fault& f, std::size_t k, const Pose& T_world_camera, const KinectParams& kp,
                   DepthImage& depth, LabelImage& labels) {
  const CameraIntrinsics& c = kp.camera;
  const double x = f.person_x0_m + f.person_step_m * static_cast<double>(k - f.first);
  const Pose T_camera_world = T_world_camera.inverse();
  std::vector<Cylinder> legs;
  for (double side : {-0.5, 0.5}) {
    Cylinder leg;
    leg.point = Eigen::Vector3d(x + side * f.leg_gap_m, -0.5 * f.leg_height_m, f.person_z_m);  // y down: above the floor
    leg.direction = Eigen::Vector3d::UnitY();
    leg.radius = f.leg_radius_m;
    leg.length = f.leg_height_m;
    legs.push_back(leg.transformed(T_camera_world));
  }
  auto nearestLeg = [&](const Ray& ray, double t_max, double* t_hit) {
    bool hit = false;
    for (const Cylinder& leg : legs) {
      double t;
      Eigen::Vector3d n;
      if (intersectCylinder(leg, ray, 1e-6, t_max, &t, &n)) {
        t_max = t;
        hit = true;
      }
    }
    *t_hit = t_max;
    return hit;
  };
  Rng rng = Rng::stream(f.seed, kPersonStream, k);
  const int W = depth.width, H = depth.height;
  std::vector<std::uint8_t> person(static_cast<std::size_t>(W) * H, 0);
  std::vector<double> disparity(person.size(), 0.0);  // ideal, for the silhouette's edge dropouts
  const double fb = c.fx * kp.baseline_m;
  const Eigen::Vector3d projector(kp.baseline_m, 0, 0);
  std::size_t covered = 0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const Eigen::Vector3d r = pixelRay(c, u, v);
      Ray ray;
      ray.dir = r.normalized();
      const double z_bg = depth.data[i] / c.depth_scale;
      double t;
      if (nearestLeg(ray, 1e3, &t) && (z_bg <= 0 || t * ray.dir.z() < z_bg)) {
        const double z = t * ray.dir.z();
        person[i] = 1;
        ++covered;
        disparity[i] = fb / z;
        depth.data[i] = kinectReading(z, kp, rng);
        labels.data[i] = depth.data[i] ? kOther : kNoReading;
        continue;
      }
      if (z_bg <= 0) continue;
      disparity[i] = fb / z_bg;
      // The projector's ray to this background point passes a leg: no pattern there, no reading.
      const Eigen::Vector3d P = z_bg * r;
      Ray shadow;
      shadow.origin = P;
      const Eigen::Vector3d to = projector - P;
      shadow.dir = to.normalized();
      double ts;
      if (nearestLeg(shadow, to.norm(), &ts) && ts < to.norm() - 1e-6) {
        depth.data[i] = 0;
        labels.data[i] = kNoReading;
      }
    }
  // Depth edges at the silhouette: the correlation window straddles the leg and what is behind it.
  std::vector<std::uint8_t> drop(person.size(), 0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      bool edge = false;
      for (int n = 0; n < 4 && !edge; ++n) {
        const int uu = u + du[n], vv = v + dv[n];
        if (uu < 0 || vv < 0 || uu >= W || vv >= H) continue;
        const std::size_t j = static_cast<std::size_t>(vv) * W + uu;
        edge = person[i] != person[j] && disparity[i] > 0 && disparity[j] > 0 &&
               std::abs(disparity[i] - disparity[j]) > kp.edge_disparity_px;
      }
      drop[i] = edge && rng.bernoulli(kp.edge_dropout);
    }
  for (std::size_t i = 0; i < drop.size(); ++i)
    if (drop[i]) {
      depth.data[i] = 0;
      labels.data[i] = kNoReading;
    }
  return static_cast<double>(covered) / (static_cast<double>(W) * H);
}

}  // namespace

std::string Fault::name() const {
  switch (kind) {
    case Kind::DepthBurst: return "depth burst " + std::to_string(static_cast<int>(std::round(100 * fraction))) + " %";
    case Kind::MissingFrame: return "missing frame";
    case Kind::OdometryJump: return "odometry jump";
    case Kind::FrozenOdometry: return "frozen odometry";
    case Kind::WheelSlip: return "wheel slip";
    case Kind::CameraShake: return "camera shake";
    case Kind::Person: return "person";
  }
  return "?";
}

Fault Fault::depthBurst(std::size_t first, std::size_t last, double fraction) {
  Fault f;
  f.kind = Kind::DepthBurst;
  f.first = first;
  f.last = last;
  f.fraction = fraction;
  return f;
}
Fault Fault::missingFrames(std::size_t first, std::size_t last) {
  Fault f;
  f.kind = Kind::MissingFrame;
  f.first = first;
  f.last = last;
  return f;
}
Fault Fault::odometryJump(std::size_t at, const Pose& jump) {
  Fault f;
  f.kind = Kind::OdometryJump;
  f.first = f.last = at;
  f.jump = jump;
  return f;
}
Fault Fault::frozenOdometry(std::size_t first, std::size_t last) {
  Fault f;
  f.kind = Kind::FrozenOdometry;
  f.first = first;
  f.last = last;
  return f;
}
Fault Fault::wheelSlip(std::size_t first, std::size_t last, double scale, double yaw_deg) {
  Fault f;
  f.kind = Kind::WheelSlip;
  f.first = first;
  f.last = last;
  f.slip_scale = scale;
  f.slip_yaw_deg = yaw_deg;
  return f;
}
Fault Fault::cameraShake(std::size_t first, std::size_t last, double shake_deg, double blur_deg) {
  Fault f;
  f.kind = Kind::CameraShake;
  f.first = first;
  f.last = last;
  f.shake_deg = shake_deg;
  f.blur_deg = blur_deg;
  return f;
}
Fault Fault::person(std::size_t first, std::size_t last) {
  Fault f;
  f.kind = Kind::Person;
  f.first = first;
  f.last = last;
  return f;
}

SequenceFrame loadFrame(const io::Dataset& ds, std::size_t k) {
  SequenceFrame f;
  f.index = k;
  f.timestamp = ds.timestamp(k);
  f.depth = ds.depth(k);
  const auto labels = ds.labels(k);
  const auto truth = ds.truePose(k);
  if (!labels || !truth) throw IoError(ds.folder() + ": frame " + std::to_string(k) + " has no ground-truth labels or pose (a simulated dataset is needed)");
  f.labels = *labels;
  f.truth = *truth;
  f.odometry = ds.odometry(k);
  return f;
}

FaultInjector::FaultInjector(const CameraIntrinsics& camera, std::vector<Fault> faults, KinectParams kinect)
    : camera_(camera), faults_(std::move(faults)), kinect_(kinect) {
  kinect_.camera = camera;
  for (const Fault& f : faults_) {
    if (f.last < f.first) throw ParameterError("Fault '" + f.name() + "': last frame before first");
    if (f.kind == Fault::Kind::DepthBurst && !(f.fraction > 0 && f.fraction <= 1))
      throw ParameterError("Fault 'depth burst': fraction must be in (0, 1]");
  }
}

SequenceFrame FaultInjector::next(SequenceFrame frame) {
  const std::size_t k = frame.index;
  if (started_ && k != last_index_ + 1)
    throw ParameterError("FaultInjector: frames must come in order (got " + std::to_string(k) + " after " +
                         std::to_string(last_index_) + ")");
  // Odometry: the faulted encoders integrate the clean increments, altered while a fault is active.
  const Pose clean = frame.odometry;
  Pose faulted = clean;
  if (started_) {
    Pose inc = last_clean_odometry_.inverse() * clean;  // this move, camera frame
    for (const Fault& f : faults_) {
      if (!f.active(k)) continue;
      if (f.kind == Fault::Kind::OdometryJump) inc = inc * f.jump;
      if (f.kind == Fault::Kind::FrozenOdometry) inc = Pose::Identity();
      if (f.kind == Fault::Kind::WheelSlip) {
        inc.translation() *= f.slip_scale;
        const Eigen::Vector3d up = last_clean_odometry_.linear().transpose() * Eigen::Vector3d::UnitY();  // yaw axis
        inc.linear() = Eigen::AngleAxisd(f.slip_yaw_deg * kDeg, up).toRotationMatrix() * inc.linear();
      }
    }
    faulted = last_odometry_ * inc;
  }
  started_ = true;
  last_index_ = k;
  last_clean_odometry_ = clean;
  last_odometry_ = faulted;
  frame.odometry = faulted;

  for (const Fault& f : faults_) {
    if (!f.active(k)) continue;
    frame.faults.push_back(f.name());
    if (f.kind == Fault::Kind::CameraShake) {
      const double decay = std::pow(-f.shake_decay, static_cast<double>(k - f.first));
      const double angle = f.shake_deg * kDeg * decay, blur = f.blur_deg * kDeg * decay;
      const Eigen::Vector3d axis = f.shake_axis.normalized();
      std::vector<Eigen::Matrix3d> rows(static_cast<std::size_t>(frame.depth.height));
      for (int v = 0; v < frame.depth.height; ++v) {
        const double a = angle + blur * (v - camera_.cy) / frame.depth.height;
        rows[static_cast<std::size_t>(v)] = Eigen::AngleAxisd(a, axis).toRotationMatrix();
      }
      rotateView(camera_, rows, frame.depth, frame.labels);
      frame.truth = frame.truth * Pose(Eigen::AngleAxisd(angle, axis));  // the central row's pose
    }
  }
  for (const Fault& f : faults_)
    if (f.active(k) && f.kind == Fault::Kind::Person)
      frame.occluded_fraction = applyPerson(f, k, frame.truth, kinect_, frame.depth, frame.labels);
  for (const Fault& f : faults_) {
    if (!f.active(k)) continue;
    if (f.kind == Fault::Kind::DepthBurst) frame.dropped_fraction = applyBurst(f, k, frame.depth, frame.labels);
    if (f.kind == Fault::Kind::MissingFrame) {
      std::fill(frame.depth.data.begin(), frame.depth.data.end(), 0);
      std::fill(frame.labels.data.begin(), frame.labels.data.end(), static_cast<std::uint8_t>(kNoReading));
      frame.dropped_fraction = 1.0;
    }
  }
  return frame;
}

void rotateView(const CameraIntrinsics& c, const std::vector<Eigen::Matrix3d>& R_rows, DepthImage& depth,
                LabelImage& labels) {
  const int W = depth.width, H = depth.height;
  if (R_rows.size() != static_cast<std::size_t>(H)) throw ParameterError("rotateView: one rotation per row needed");
  DepthImage out(W, H, 1, 0);
  LabelImage lab(W, H, 1, kNoReading);
  for (int v = 0; v < H; ++v) {
    const Eigen::Matrix3d& R = R_rows[static_cast<std::size_t>(v)];
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3d r0 = R * pixelRay(c, u, v);  // this pixel's ray in the unturned camera
      if (r0.z() <= 1e-6) continue;
      const double u0 = c.fx * r0.x() / r0.z() + c.cx, v0 = c.fy * r0.y() / r0.z() + c.cy;
      const int iu = static_cast<int>(std::lround(u0)), iv = static_cast<int>(std::lround(v0));
      if (iu < 0 || iv < 0 || iu >= W || iv >= H) continue;
      const std::uint16_t d0 = depth.at(iu, iv);
      if (!d0) continue;
      // Same point, new camera: a rotation about the optical centre keeps the range along the ray, so
      // z' = z0 / r0.z (the ray r' has z = 1).
      const double z = d0 / c.depth_scale / r0.z();
      const double raw = std::round(z * c.depth_scale);
      if (raw < 1 || raw > 65535) continue;
      out.at(u, v) = static_cast<std::uint16_t>(raw);
      lab.at(u, v) = labels.at(iu, iv);
    }
  }
  depth = std::move(out);
  labels = std::move(lab);
}

}  // namespace demoseg::sim
