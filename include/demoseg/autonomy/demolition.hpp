#pragma once
// The closed-loop autonomous demolition (issue 7; the paper's Sect. 2-3 and 6.2): approach and align to the
// wall, survey it, split it into sub-tasks the arm covers from one base pose, choose and check contact points,
// plan each push with SBL, push, and verify every push with change detection until no valid contact is left.
// docs/autonomy.md has the loop, its contracts and its figures.
//
// The loop talks to a robot only through RobotInterface (base motion with odometry, a snapshot with the arm
// parked, arm execution), so the same loop runs on the simulator (sim_robot.hpp) and, later, on a real robot.
// It never reads ground truth: GroundTruth is an optional observer used only to log true figures beside the
// measured ones. PCL, OMPL and the simulator stay out of this header.
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "demoseg/autonomy/landmarks.hpp"
#include "demoseg/core/image.hpp"
#include "demoseg/core/types.hpp"
#include "demoseg/robot/collision.hpp"
#include "demoseg/robot/youbot.hpp"

namespace demoseg::autonomy {

/// A depth snapshot taken with the arm parked out of view, and the odometry's camera pose at that moment
/// (camera to odometry frame).
struct Snapshot {
  DepthImage depth;
  RgbImage rgb;  ///< registered to depth (may be empty)
  CameraIntrinsics camera;
  Pose odometry_camera = Pose::Identity();
  double time_s = 0;
  /// The camera's tilt as its sensor reads it (the Kinect's accelerometer, up positive; 0 on a fixed mount):
  /// the extrinsic of this snapshot is T_base_camera * robot::kinectTiltMotion(camera_tilt_rad, pivot), and
  /// odometry_camera includes it.
  double camera_tilt_rad = 0;
};

/// What the robot reports after executing an arm motion.
struct ArmExecution {
  bool completed = true;    ///< false: stopped by a collision (the arm was brought back to park)
  bool collision = false;
  std::string what;         ///< the first body pair in contact, e.g. "tool vs tube 2"
};

class RobotInterface {
 public:
  virtual ~RobotInterface() = default;
  virtual const robot::YoubotModel& model() const = 0;
  virtual Snapshot snapshot() = 0;
  /// The odometry's base pose (base to odometry frame).
  virtual Pose odometryBase() const = 0;
  /// Commanded base motion in the base frame: translate (dx sideways, dz forward), then turn dyaw about the
  /// vertical (y down: positive turns forward toward +x).
  virtual void moveBase(double dx_m, double dz_m, double dyaw_rad) = 0;
  /// Arm motion from park along `path` (joint waypoints, straight in joint space between them), then the push
  /// along `approach`, then back the same way to park.
  virtual ArmExecution executeArm(const std::vector<robot::JointVector>& path,
                                  const std::vector<robot::JointVector>& approach) = 0;
  /// The camera's tilt motor (a Kinect v1's): its range either way, 0 for a fixed mount.
  virtual double maxCameraTilt() const { return 0.0; }
  /// Commands the tilt (rad, up positive, within maxCameraTilt()) and waits for the motor to settle; where
  /// it ends is the next snapshot's camera_tilt_rad, not necessarily the command.
  virtual void tiltCamera(double /*tilt_rad*/) {}
};

/// The waypoints of one executeArm() motion as a robot that follows position commands runs it: out along
/// `path`, in along `approach`, back out along it to path.back(), and back along `path` to its start.
std::vector<robot::JointVector> armRoundTrip(const std::vector<robot::JointVector>& path,
                                             const std::vector<robot::JointVector>& approach);

/// Ground truth, for the log only (the simulator knows it; a real robot does not).
struct PushTruth {
  int pushed = 0, fallen = 0, blocked = 0;
  int walled_in = 0;  ///< bricks with a walled-in tube behind them that the tool hit (a collision)
  /// The lowest course (0 at the floor) of the bricks the tool hit, pushed or held; -1 when it hit none.
  /// A contact aims at its course's centre, so another course means the pose put the tool off by half a
  /// course or more.
  int course_hit = -1;
  double removed_area_m2 = 0;
};
class GroundTruth {
 public:
  virtual ~GroundTruth() = default;
  virtual PushTruth lastPush() const = 0;
  virtual double trueProgress() const = 0;         ///< demolished front area / the wall's front area
  virtual Pose trueBase() const = 0;               ///< base to world
  virtual Plane trueWallPlane() const = 0;         ///< world frame, normal toward the robot
  virtual int removableBricks() const = 0;         ///< not held by a tube
  virtual int demolishedBricks() const = 0;
  /// The removable bricks still standing, each as (course, centre along the wall in m): what a run left.
  virtual std::vector<std::pair<int, double>> standingRemovable() const { return {}; }
  virtual int collisions() const = 0;
  /// Pushes that hit a brick with a walled-in tube behind it (issue 8; counted in collisions() too).
  virtual int walledInPushes() const { return 0; }
};

/// What the supervisor designated with the laser (issue 8; docs/hri.md), in the model frame: the contacts keep
/// the tool off every brick a walled-in tube or a no-go region may lie behind, and the arm keeps its clearance
/// from the tubes as from the tubes it found itself.
struct Designated {
  std::vector<robot::Capsule> tubes;                ///< walled-in tubes, one capsule per axis segment
  std::vector<std::vector<Eigen::Vector3d>> no_go;  ///< no-go regions: polygons on the wall's face
  std::vector<Eigen::Vector3d> waypoints;           ///< the way-points they came from (drawn in the views)
  /// Sequences the designation could not turn into a primitive (hri's status and message, e.g. outside_wall):
  /// the supervisor meant something the robot does not have, so the loop does not start while any is here.
  std::vector<std::string> rejected;
};

struct DemolitionParams {
  /// The masonry unit (width, height, depth), which the crew knows: contact rows are laid at its course
  /// centres above the floor and columns every quarter unit, so that each brick offers contacts clear of its
  /// joints.
  Eigen::Vector3d brick_size_m{0.07, 0.045, 0.035};
  // Approach (item 6).
  double max_wall_distance_m = 2.6;   ///< the robot starts within this of the wall: farther surfaces are ignored
  double align_yaw_tol_deg = 0.3;     ///< servo until the measured error is below these ...
  double align_dist_tol_m = 0.004;
  int max_align_iterations = 8;       ///< ... or give up with status "approach_failed"
  double search_step_deg = 15;        ///< turn in place by this when no wall is in view ...
  int max_search_turns = 4;           ///< ... alternating sides, up to +-30 deg from the start heading
  /// The wall faces the robot: a plane seen more than this off the heading (a room's side wall at grazing
  /// incidence) is set aside and the next plane in view tried, at most max_wall_candidates planes a view.
  double max_wall_incidence_deg = 45;
  int max_wall_candidates = 3;
  /// Snapshots the survey takes after its own, from the same pose, to fit the tubes again: a tube one
  /// view's RANSAC missed (a thin one) is added from them; one that overlaps a known tube is not.
  int survey_tube_looks = 2;
  double survey_margin = 0.85;        ///< the survey standoff puts the wall in this fraction of the view
  double min_survey_standoff_m = 0.8; ///< base centre to the wall
  double max_survey_standoff_m = 2.0;
  // Sub-tasks (item 3).
  double cluster_tolerance_m = 0.02;  ///< Euclidean clustering of the remaining wall points
  int min_cluster_points = 40;
  double subregion_width_m = 0.30;    ///< one base pose covers this much of the wall sideways
  /// Working standoffs tried, farthest first: the camera (0.10 m ahead of the base centre) stays beyond the
  /// Kinect's 0.5 m minimum range; the low courses need the closer ones.
  std::vector<double> standoffs_m{0.70, 0.68, 0.66};
  /// Tried only for the contacts none of standoffs_m reaches: the top courses of a wall taller than the arm
  /// reaches from 0.66 m (about 0.5 m high), which it reaches closer in only with the tool tilted steeply up.
  /// The camera is then 0.52-0.54 m from the wall, just beyond the Kinect's minimum range.
  std::vector<double> close_standoffs_m{0.64, 0.62};
  double relocate_tol_m = 0.01, relocate_tol_deg = 1.0;
  int max_relocate_iterations = 4;
  // Contact points (item 4).
  double min_contact_height_m = 0.035;   ///< tool radius + floor clearance + margin
  /// From every primitive's surface to the tool's at the contact, and to every arm body along the path: the
  /// cylinder fits are good to a few mm at 0.6-0.9 m; 1.5 cm still lets the arm work the courses next to a
  /// horizontal tube.
  double obstacle_clearance_m = 0.015;
  double check_radius_m = 0.015;         ///< the latest snapshot must show intact wall within this
  double intact_fraction = 0.6;          ///< of the observed points there, on the wall
  int min_observed_points = 4;
  double wall_band_m = 0.01;             ///< on the wall: within this of the plane
  std::vector<double> approach_tilts_deg{0, 15, -15, 30, -30, 45, -45};  ///< down positive
  /// Joint-5 rolls of the offset pusher, tried in this order at each tilt (so a horizontal push with the
  /// bracket up comes before a tilted one with it down): at 0 the rod hangs 0.15 m below the wrist (the low
  /// courses, horizontally); turned up near 180 deg (167, within joint 5's limits) it pushes above the wrist
  /// and reaches 0.475-0.57 m horizontally from 0.66 m, where roll 0 needs 45 deg up above 0.47 m and
  /// nothing at roll 0 reaches a 1.0 x 0.6 m wall's top course (docs/robot.md "Reach").
  std::vector<double> approach_rolls_deg{0, 167};
  /// The registered base's error along the wall normal that a tilted contact allows for: the tool goes in
  /// along a line fixed to the base, so a wall e nearer than the pose says meets it e tan(tilt) lower (tilted
  /// up) or higher (tilted down). Measured where a 47 deg contact touched the course below (1.0 x 0.6 m wall,
  /// seed 4, from 0.62 m): the wall 4.8 mm nearer than the pose, and 3.4 mm of height error besides, against
  /// the contact's 3 mm margin. Dead-reckoned poses add their odometry bound.
  double normal_error_m = 0.008;
  double max_approach_deviation_deg = 25;  ///< sideways, off joint 1's axis
  double failed_push_fraction = 0.2;     ///< a push measured below this fraction of a brick face removed nothing
  /// A registered pose off by a few tenths of a degree puts the propagated plane millimetres off the face at
  /// a push far from the view's centre (the top course, seen tilted up: 1 cm on the 1.0 x 0.6 m wall's seed 1,
  /// where the face read as in front of the plane and counted twice). When the face re-fitted in the before
  /// view departs from it by more than this at a corner of what the push may take, the diff uses the face
  /// (dead-reckoned poses always do). Half the diff's 5 mm see-through floor. > 0
  double face_refit_threshold_m = 0.0025;
  /// Every pose of a moved base that comes from registration (a relocation, a re-survey's chain, a return
  /// from a wide view, a wide view's pair) is checked on the tubes the survey fitted (landmarks.hpp): contradicted, it is
  /// re-localised along the wall on them, or taken as not registered. On a brick wall ICP has false minima
  /// along it once demolition has moved its edges. Off: every registration is taken as it is.
  bool tube_check = true;
  /// Where that check had no say (no tube across the wall in view) or was off, or the pose is dead-reckoned,
  /// the pose's position along the wall is unchecked, and the tubes along the wall are taken this much longer
  /// at each end by the contact checks and the planner. Registration's error along the wall, which the
  /// plane and the floor do not hold, reached 22-35 mm late in the task on the 1.0 x 0.6 m wall (session 22,
  /// registered poses, p90 7 mm), and twice the tool met a horizontal tube's end that way. 0: off.
  double unchecked_along_margin_m = 0.03;
  /// A re-survey that registers neither to the reference nor by chain is placed on what its view measures
  /// without ICP: its dead-reckoned pose turned and moved so that its own view of the face lies on the
  /// survey's plane (by at most these: the odometry's drift over a few sub-tasks), then checked and
  /// re-localised along the wall on the tubes across it, which the re-survey's view holds; the floor holds
  /// the height. Without a tube across the wall to confirm it, the re-survey fails as before. 0: never moved.
  double resurvey_face_max_m = 0.03, resurvey_face_max_deg = 2.0;
  TubeCheckParams tube_check_params;
  /// Opt-in (off by default, see docs/autonomy.md): a push whose brick, its neighbours in the course and
  /// the course above (what the push may take or make fall) are not all this many pixels inside the working
  /// pose's view is measured from farther back: before and after snapshots from a pose backed off along the
  /// normal (the nearest, on a 2 cm grid, up to the survey standoff, that sees them), then back to work. At
  /// the 0.66 m working standoff the Kinect's 43 deg vertical view spans about 0.5 m of wall, so on walls
  /// taller than that the top courses are otherwise only partly in the diff. 4 px is a good value: the diff
  /// reads up to the image's last rows, and the bottom course's foot lies within 8 px of them at the
  /// mock-up's working poses. Off because it is not safe yet: the extra views and returns need poses the
  /// reference no longer gives late in the task, registering the views to each other leaves the translation
  /// along the wall to the bricks' joints and holes (a wall and a floor are two planes), and on the
  /// 1.0 x 0.6 m wall one seed in six then drove the tool into a tube at the wall's end (docs/autonomy.md).
  /// Negative: off.
  double wide_view_margin_px = -1;
  /// With a camera that tilts (RobotInterface::maxCameraTilt() > 0), a push whose region (as above) is not
  /// this many pixels inside the view is measured with the camera tilted instead: the smallest tilt, on a
  /// 3 deg grid, that sees it. The base does not move, so the arm's pose stays the working pose's, and the
  /// before and after snapshots share one camera pose (the motor does not move between them). The tilted
  /// views also feed the wall map, so the contacts they see can be checked. Negative: off. When it is on
  /// and the camera tilts, wide_view_margin_px is not used.
  /// 12 px: the diff's 1 cm voxels span 8-10 px at the working standoffs, and a region's rim voxels must be
  /// seen in both frames. With 4 px (before session 22) a bottom-course push whose rim was 4 px above the
  /// image's lower edge measured 43.9 of 50 cm^2 (1.0 x 0.6 m wall, seed 3).
  double tilt_view_margin_px = 12;
  // Low level (item 5).
  double push_depth_m = 0.02;
  std::uint32_t planner_seed = 1;
  std::size_t planner_iterations = 20000;
  int max_pushes = 0;                    ///< 0: three times the courses x columns of the surveyed wall
  std::string variant = "odom-refined";  ///< the propagator's variant
  /// Relocations in a row that may fall back on odometry from the last registered frame when registration
  /// to the survey is lost (late in the task most of the wall a working pose sees is gone); one more stops the
  /// loop with status "lost".
  int max_dead_reckoned = 2;
  /// The base drives on the floor the survey stood on: a registered pose keeps its position along the floor
  /// and its heading, and takes its height, pitch and roll from the survey's base. Registration to a wall
  /// and a floor leaves the slide along the wall's vertical to the bricks' joints, and it slid by up to
  /// 36 mm (1.0 x 0.6 m wall, seed 5): the tool then hit a course low. Off for a base that can pitch (rubble under
  /// a wheel), where registration's full pose is the better guess. SubtaskLog::off_floor_* say how far each
  /// relocation's registration was from the floor.
  bool base_on_floor = true;
  /// With base_on_floor, a registered pose farther off the survey's floor than this (height, or pitch and
  /// roll) is taken as lost (the registration latched onto the wrong bricks), not levelled: more than one and
  /// a half 5 cm courses, or more than the mount and a flat floor tilt.
  double max_off_floor_m = 0.08, max_off_floor_deg = 3.0;
  /// A relocation is dead-reckoned only on odometry that agrees with the commanded move within this much
  /// plus this fraction of the path (a turn counting 0.3 m per rad): the youBot's wheel odometry drifts by
  /// 1-3 % of the path; more is a fault (a jump, a slipping wheel), and the loop re-surveys instead.
  double odometry_tolerance_m = 0.01;
  double odometry_tolerance_fraction = 0.05;
  /// Then the robot drives back to the survey pose and, if registration holds there, makes that view the new
  /// reference (at most this many times); otherwise the loop stops with "lost".
  int max_resurveys = 3;
  /// A snapshot the propagator reports Degraded (an odometry fault it re-localised, a shaken camera, someone
  /// between the robot and the wall) is not one to start a push from, nor to measure a push with: the robot
  /// stands still and looks again, up to this many times; a relocation still degraded then counts as not
  /// registered (toward max_dead_reckoned), a push's verification is logged with its status.
  int max_degraded_retakes = 3;
  std::uint64_t seed = 1;                ///< RANSAC seeds
  void validate() const;                 ///< throws ParameterError
};

struct ContactCheck {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< model frame (frame-0 camera)
  double height_m = 0, along_m = 0;                 ///< above the floor, along the wall
  /// "ok", "demolished", "gap" (no wall there at the survey either: a running bond's end), "unobserved",
  /// "obstacle", "designated" (the tool would enter a brick a designated primitive may lie behind),
  /// "unreachable", "failed_before", "no_path_before"
  std::string status;
  double tilt_deg = 0;
  double roll_deg = 0;  ///< the pusher's roll the contact is reached with (DemolitionParams::approach_rolls_deg)
};

/// The world model at a step, for the remote supervisor's 3D page (`demoseg serve`, issue 8 item 6): model
/// frame. The cloud is every 4th pixel of the snapshot (about 19k points at 640x480), because the page shows
/// where things are, not the sensor's resolution, and a run folder keeps one per push.
struct SceneSnapshot {
  /// Label of a reading seen through a demolished region (where the survey saw wall): after the dataset's
  /// codes (kNoReading .. kOther), so the page can colour what the pushes removed.
  static constexpr std::uint8_t kDemolished = 4;
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> labels;  ///< per point: kWall, kObstacle, kOther, or kDemolished
  bool labelled = false;             ///< false: the frame was lost, every label is kOther
  /// The propagator lost the frame and the loop went on with its pose from odometry: the labels are the
  /// survey's wall plane's under that pose (a band for its error), not the propagator's.
  bool labels_from_plane = false;
  /// The wall's face: a rectangle (left foot, right foot, right top, left top) and its normal (toward the robot).
  std::array<Eigen::Vector3d, 4> wall{};
  Eigen::Vector3d wall_normal = Eigen::Vector3d::UnitZ();
  std::vector<Cylinder> tubes;       ///< fitted at the survey
  Designated designated;             ///< what the supervisor designated
  /// Readings between the wall and the robot that no primitive explains, as the 2 cm voxels (spheres) the
  /// planner and the contact checks avoid (a pipe above the wall, an object the fitting did not take).
  std::vector<robot::Capsule> unexplained;
  Pose camera = Pose::Identity();    ///< the snapshot's camera in the model frame
  std::optional<Eigen::Vector3d> pushed;  ///< the contact pushed at this step
};

struct StepLog {
  int step = 0;
  int subtask = 0;
  Pose base_estimate = Pose::Identity();  ///< base to model frame (frame-0 camera)
  std::optional<Pose> base_true;          ///< base to world (ground truth, when known)
  ContactCheck contact;
  int contacts_checked = 0, contacts_rejected = 0;
  std::string plan_status;
  double plan_ms = 0;         ///< planning CPU time of this push (goals, SBL, simplification)
  double perception_ms = 0;   ///< propagation + diff + contact checks
  std::string frame_status;   ///< the propagator's status of the snapshot after the push
  std::string frame_message;  ///< and why, when it is not "ok" (the propagator's message)
  bool dead_reckoned = false; ///< its pose came from odometry (registration lost), not from registration
  int retakes = 0;            ///< snapshots taken again because the propagator reported them Degraded
  bool collision = false;
  std::string collision_what;
  double measured_area_m2 = 0;
  /// Of measured_area_m2, what the diff completed behind a tube from the courses (DiffResult::occlusion_fill_m2).
  double occlusion_fill_m2 = 0;
  /// The push was measured from a backed-off pose (wide_view_margin_px): its standoff, else 0.
  double measured_standoff_m = 0;
  /// The camera's tilt (its sensor's reading, deg) for the push's before and after snapshots.
  double camera_tilt_deg = 0;
  /// That pair was registered to itself (the reference no longer overlapped enough), not to the reference.
  bool pair_registered = false;
  /// The diff's wall plane was re-fitted to the intact face (a dead-reckoned pose; refitFacePlane): by how
  /// much it moved at the contact and turned.
  bool plane_refit = false;
  double plane_refit_offset_mm = 0, plane_refit_angle_deg = 0;
  double progress = 0;                    ///< estimated, 0..1
  std::optional<PushTruth> truth;
  std::optional<double> true_progress;
  RgbImage view;                          ///< the augmented front view after the step (if requested)
  SceneSnapshot scene;                    ///< the 3D world model after the step (if views were requested)
};

struct SubtaskLog {
  int index = 0;
  double along_min_m = 0, along_max_m = 0;  ///< the sub-region along the wall
  double standoff_m = 0;
  int contacts = 0;                         ///< planned
  Eigen::Vector3d base_target = Eigen::Vector3d::Zero();  ///< (along, standoff, yaw) in the wall frame
  double reached_error_m = 0, reached_error_deg = 0;      ///< measured by registration after relocating
  bool dead_reckoned = false;                             ///< registration was lost: the pose is odometry's
  /// The relocation's registered base off the survey's floor (DemolitionParams::base_on_floor): height,
  /// and tilt (pitch and roll); removed from the pose when base_on_floor is set.
  double off_floor_m = 0, off_floor_deg = 0;
  int retakes = 0;                                        ///< degraded snapshots taken again (all attempts)
  /// Relocation snapshots that did not register and whose odometry disagreed with the commanded move
  /// (DemolitionParams::odometry_tolerance_m): each sent the robot to re-survey instead of dead-reckoning.
  int odometry_faults = 0;
  /// A re-survey that did not register to the reference and was registered to the last frame that had.
  bool resurvey_chained = false;
  std::optional<double> true_error_m, true_error_deg;     ///< ground truth
  /// Ground truth: the base's error along the wall (against the survey's pose, which the truth also has),
  /// which neither the plane nor the floor shows.
  std::optional<double> true_along_error_m;
};

struct ApproachLog {
  int search_turns = 0, iterations = 0;
  double standoff_m = 0;                  ///< the survey standoff planned
  double measured_error_m = 0, measured_error_deg = 0;
  std::optional<double> true_error_m, true_error_deg;
};

struct DemolitionReport {
  /// "done" (no valid contact left), "approach_failed", "lost", "max_pushes", "designation_rejected" (a
  /// designated primitive is not on the surveyed wall: nothing was pushed), "error"
  std::string status;
  std::string message;
  bool device_error = false;  ///< status "error" from a DeviceError: the robot or its sensor failed
  ApproachLog approach;
  std::vector<SubtaskLog> subtasks;
  std::vector<StepLog> steps;
  double wall_area_m2 = 0;                ///< estimated initial wall area (the survey)
  double progress = 0;
  std::optional<double> true_progress;
  int collisions = 0;
  Designated designated;                  ///< what the loop kept away from (model frame)
  std::vector<std::string> designation_rejected;  ///< per refused primitive: which, where, why
  /// Status "done": why the candidate contacts of the last pass were not pushed, by ContactCheck::status
  /// ("no_path": the planner found none), each candidate once; empty when the wall had no candidate left.
  std::map<std::string, int> last_pass_rejections;
  /// The tube check (DemolitionParams::tube_check): poses it moved along the wall, poses it refused, and per
  /// event what it saw.
  int tube_relocalised = 0, tube_rejected = 0;
  std::vector<std::string> tube_events;
  int tube_refined = 0;                   ///< consistent poses the tube check refined along the wall
  std::vector<double> tube_refine_abs_m;  ///< by how much, each
  RgbImage final_view;
  SceneSnapshot final_scene;              ///< from the survey pose at the end
};

class DemolitionLoop {
 public:
  /// `truth` may be null. Throws ParameterError for bad params.
  DemolitionLoop(RobotInterface& robot, DemolitionParams params = {}, const GroundTruth* truth = nullptr);
  ~DemolitionLoop();
  /// Called after each step (for a progress bar, a live view, the log); `views` asks for StepLog::view.
  void onStep(std::function<void(const StepLog&)> callback, bool views = true);
  /// Designated primitives (walled-in tubes, issue 8) the contacts and the arm must keep away from, in the
  /// model frame; call before run() or between steps.
  void addDesignatedObstacles(const std::vector<robot::Capsule>& capsules);
  /// Walled-in tubes, no-go regions and their way-points (issue 8), in the model frame.
  void addDesignated(const Designated& designated);
  /// Called once the robot stands at the survey pose, with the survey's snapshot, before the first plan:
  /// where a designation episode runs (the camera there is the model frame). Call addDesignated from it.
  void onSurvey(std::function<void(const Snapshot& survey)> callback);
  DemolitionReport run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace demoseg::autonomy
