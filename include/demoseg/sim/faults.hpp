#pragma once
// Fault injection over a simulated sequence (issue 11, docs/reliability.md): what a dusty sensor, slipping
// wheels, a shaking mount and a person in the way do to the frames a robot receives, with the simulator's
// ground truth kept consistent (a shaken camera's true pose is the shaken one; pixels a person covers are no
// longer wall). The faults act on frames as the robot gets them (depth image, odometry) so that any dataset
// the simulator wrote can be replayed through them; odometry faults are integrated as the encoders would
// integrate them (a missed motion stays missed in every later pose).
//
//   sim::FaultInjector inj(dataset.camera(), {sim::Fault::frozenOdometry(10, 12)});
//   for (k...) { sim::SequenceFrame f = inj.next(sim::loadFrame(dataset, k)); prop.process(f.depth, ...); }
#include <cstdint>
#include <string>
#include <vector>

#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/sim/kinect.hpp"

namespace demoseg::sim {

/// One frame as the robot receives it, with the simulator's truth.
struct SequenceFrame {
  std::size_t index = 0;           ///< frame number in the sequence
  double timestamp = 0.0;
  DepthImage depth;                ///< raw units, 0 = no reading
  LabelImage labels;               ///< ground-truth labels of what each pixel measures (kNoReading where none)
  Pose odometry = Pose::Identity();  ///< camera-to-world, what the wheel odometry reports
  Pose truth = Pose::Identity();     ///< camera-to-world true pose (a rolling-shutter frame: its central row's)
  std::vector<std::string> faults;   ///< names of the faults active in this frame
  double dropped_fraction = 0.0;   ///< of the image's pixels, readings a depth burst removed
  double occluded_fraction = 0.0;  ///< of the image's pixels, those a person covers (reading or not)
};

/// Frame k of a simulated dataset folder (it must have ground-truth poses and labels); throws IoError if not.
SequenceFrame loadFrame(const io::Dataset& dataset, std::size_t k);

struct Fault {
  enum class Kind { DepthBurst, MissingFrame, OdometryJump, FrozenOdometry, WheelSlip, CameraShake, Person };
  Kind kind = Kind::DepthBurst;
  std::size_t first = 0, last = 0;  ///< frames affected, inclusive (a jump happens at `first`)
  // DepthBurst: blobs of missing readings (a dusty or wet patch, IR interference) covering this fraction of
  // the image, in `blobs` elliptical patches at random places (seeded per frame).
  double fraction = 0.3;
  int blobs = 3;
  // OdometryJump: a one-off error added to the odometry increment at `first` (camera frame), and kept.
  Pose jump = Pose::Identity();
  // WheelSlip: the encoders report `slip_scale` times the true translation of each move in [first, last]
  // and an extra heading change of `slip_yaw_deg` per move (one side's wheels spinning).
  double slip_scale = 2.0;
  double slip_yaw_deg = 1.0;
  // CameraShake: the mount oscillates after a relocation; sampled at the snapshots the swing is
  // `shake_deg` at `first` and decays by `shake_decay` (sign alternating) per frame. During each frame's
  // rolling-shutter readout the camera turns by `blur_deg` (scaled by the same decay) from the top row to the
  // bottom one: a non-rigid frame, blur as small rotations within it.
  double shake_deg = 1.5;
  double shake_decay = 0.5;
  double blur_deg = 0.3;
  Eigen::Vector3d shake_axis = Eigen::Vector3d(1.0, 0.0, 0.4);  ///< camera frame; mostly pitch, some yaw
  // Person: two legs (vertical cylinders from the floor, world frame) walking along x at world z =
  // `person_z_m` (between the robot and the wall), from x = `person_x0_m` by `person_step_m` per frame.
  double person_z_m = -0.22;
  double person_x0_m = -0.30;
  double person_step_m = 0.15;
  double leg_radius_m = 0.065;
  double leg_gap_m = 0.20;    ///< between the legs' axes
  double leg_height_m = 0.9;
  std::uint64_t seed = 1;

  bool active(std::size_t k) const { return k >= first && k <= last; }
  std::string name() const;

  static Fault depthBurst(std::size_t first, std::size_t last, double fraction);
  static Fault missingFrames(std::size_t first, std::size_t last);
  static Fault odometryJump(std::size_t at, const Pose& jump);
  static Fault frozenOdometry(std::size_t first, std::size_t last);
  static Fault wheelSlip(std::size_t first, std::size_t last, double scale, double yaw_deg);
  static Fault cameraShake(std::size_t first, std::size_t last, double shake_deg, double blur_deg);
  static Fault person(std::size_t first, std::size_t last);
};

/// Applies a list of faults to consecutive frames. Stateful (odometry faults integrate): feed the frames of
/// one sequence in order, from its first frame.
class FaultInjector {
 public:
  FaultInjector(const CameraIntrinsics& camera, std::vector<Fault> faults, KinectParams kinect = {});
  SequenceFrame next(SequenceFrame frame);
  const std::vector<Fault>& faults() const { return faults_; }

 private:
  CameraIntrinsics camera_;
  std::vector<Fault> faults_;
  KinectParams kinect_;
  bool started_ = false;
  std::size_t last_index_ = 0;
  Pose last_clean_odometry_ = Pose::Identity(), last_odometry_ = Pose::Identity();
};

/// The depth and labels of a camera turned by R_v (camera-to-original rotation) per row v, from an image of
/// the unturned one: a pure rotation about the optical centre, resampled by nearest pixel (exact away from
/// depth edges; pixels that come from outside the original view have no reading).
void rotateView(const CameraIntrinsics& camera, const std::vector<Eigen::Matrix3d>& R_rows, DepthImage& depth,
                LabelImage& labels);

}  // namespace demoseg::sim
