#include "demoseg/autonomy/demolition.hpp"

#include <time.h>

#include <algorithm>
#include <map>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include "demoseg/change/diff.hpp"
#include "demoseg/change/progress.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/io/plot.hpp"
#include "demoseg/planning/arm_planner.hpp"
#include "demoseg/segmentation/propagator.hpp"
#include "demoseg/segmentation/wall_plane.hpp"

namespace demoseg::autonomy {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

Eigen::Vector3d pixelPoint(const DepthImage& d, const CameraIntrinsics& c, int u, int v) {
  const double z = d.at(u, v) / c.depth_scale;
  return {(u - c.cx) * z / c.fx, (v - c.cy) * z / c.fy, z};
}

// Base-frame increment (dx, dz, dyaw) that takes pose `from` to pose `to` (both base to the same frame),
// in RobotInterface::moveBase's order: translate, then turn about the base's vertical (y).
Eigen::Vector3d increment(const Pose& from, const Pose& to) {
  const Pose d = from.inverse() * to;
  return {d.translation().x(), d.translation().z(), std::atan2(d.linear()(0, 2), d.linear()(2, 2))};
}

// The wall as the loop sees it, in some frame: its plane (normal toward the robot), the floor's up direction
// in it, and coordinates (along the wall, height above the floor, distance in front of the face).
struct WallFrame {
  Eigen::Vector3d o, e, u, n;
  WallFrame() = default;
  // `base` is a base pose (base to this frame) standing on the floor in front of the wall.
  WallFrame(const Plane& plane, const Pose& base) {
    n = plane.normal();
    const Eigen::Vector3d up = base.linear() * Eigen::Vector3d(0, -1, 0);
    u = (up - up.dot(n) * n).normalized();
    e = u.cross(n);
    const Eigen::Vector3d b = base.translation();
    o = b - plane.signedDistance(b) * n;
  }
  Eigen::Vector3d point(double along, double height, double front = 0.0) const { return o + along * e + height * u + front * n; }
  double along(const Eigen::Vector3d& p) const { return (p - o).dot(e); }
  double height(const Eigen::Vector3d& p) const { return (p - o).dot(u); }
  double front(const Eigen::Vector3d& p) const { return (p - o).dot(n); }
  /// Where the ray from `eye` (in front of the face) to `q` (behind it) crosses the wall plane.
  Eigen::Vector3d crossing(const Eigen::Vector3d& eye, const Eigen::Vector3d& q) const {
    return eye + (q - eye) * (front(eye) / (front(eye) - front(q)));
  }
  /// Base pose standing `standoff` in front of the wall at `along`, facing it.
  Pose basePose(double along, double standoff) const {
    Pose T = Pose::Identity();
    T.linear().col(0) = e;
    T.linear().col(1) = -u;
    T.linear().col(2) = -n;
    T.translation() = o + along * e + standoff * n;
    return T;
  }
};

// What the latest snapshot shows of each 1 cm cell of the wall plane, and what earlier ones showed.
class WallMap {
 public:
  static constexpr double kCell = 0.01;
  void reset(double a0, double a1, double h0, double h1) {
    a0_ = a0;
    h0_ = h0;
    na_ = std::max(1, int(std::ceil((a1 - a0) / kCell)));
    nh_ = std::max(1, int(std::ceil((h1 - h0) / kCell)));
    cells_.assign(std::size_t(na_) * nh_, Cell{});
  }
  struct Cell {
    int stamp = -1;          // snapshot that last observed the cell
    int wall = 0, hole = 0;  // its points on the wall and behind it, in that snapshot
  };
  void observe(const WallFrame& wf, const DepthImage& d, const CameraIntrinsics& c, const Pose& T_model_cam,
               double band, int stamp, int step = 2) {
    const Eigen::Vector3d eye = T_model_cam.translation();
    const bool in_front = wf.front(eye) > 0;
    for (int v = 0; v < d.height; v += step) {
      for (int u = 0; u < d.width; u += step) {
        if (d.at(u, v) == 0) continue;
        Eigen::Vector3d p = T_model_cam * pixelPoint(d, c, u, v);
        const double f = wf.front(p);
        if (f > band) continue;  // in front of the wall: an obstacle hides the cell, nothing is learnt
        // A reading behind the wall says where its ray went through the wall plane, not where it ended: the
        // room behind a hole is metres back, and its own height is the hole's plus the ray's rise (20 cm
        // over half a metre for a camera looking up at the top courses), which marked standing bricks above
        // a hole as gone.
        if (f < -band && in_front) p = wf.crossing(eye, p);
        Cell* cell = at(wf.along(p), wf.height(p));
        if (!cell) continue;
        if (cell->stamp != stamp) *cell = Cell{stamp, 0, 0};
        (f >= -band ? cell->wall : cell->hole)++;
      }
    }
  }
  const Cell* at(double along, double height) const { return const_cast<WallMap*>(this)->at(along, height); }
  Cell* at(double along, double height) {
    const int i = int(std::floor((along - a0_) / kCell)), j = int(std::floor((height - h0_) / kCell));
    if (i < 0 || j < 0 || i >= na_ || j >= nh_) return nullptr;
    return &cells_[std::size_t(j) * na_ + i];
  }
  /// Points on the wall and points behind it within `r` of (along, height), in snapshot `stamp` (< 0: in the
  /// latest snapshot that saw each cell).
  std::pair<int, int> counts(double along, double height, double r, int stamp) const {
    int w = 0, h = 0;
    for (double da = -r; da <= r + 1e-9; da += kCell) {
      for (double dh = -r; dh <= r + 1e-9; dh += kCell) {
        if (da * da + dh * dh > r * r + 1e-12) continue;
        const Cell* c = at(along + da, height + dh);
        if (c && c->stamp >= 0 && (stamp < 0 || c->stamp == stamp)) {
          w += c->wall;
          h += c->hole;
        }
      }
    }
    return {w, h};
  }
  /// Area of the cells whose centre lies in `outline` (along, height) that were seen as wall, or that were
  /// not seen and `hidden` says an obstacle hides.
  template <typename Hidden>
  double areaInside(const WallRegion& outline, const Hidden& hidden) const {
    // A cell the outline crosses counts by the share of it inside (4 x 4 samples): counted whole or not at
    // all by its centre, a wall edge that runs near the cells' centres (the mock-up's 40.5 cm top on a 1 cm
    // grid) would move the area by a whole row, 2.5 %, with a millimetre of survey pose.
    constexpr int kSub = 4;
    double n = 0;
    for (int j = 0; j < nh_; ++j) {
      for (int i = 0; i < na_; ++i) {
        const Cell& c = cells_[std::size_t(j) * na_ + i];
        const Eigen::Vector2d q(a0_ + (i + 0.5) * kCell, h0_ + (j + 0.5) * kCell);
        const bool wall = c.stamp >= 0 ? c.wall >= c.hole : hidden(q);
        if (!wall) continue;
        int inside = 0;
        for (int sj = 0; sj < kSub; ++sj)
          for (int si = 0; si < kSub; ++si)
            inside += outline.contains(q + kCell * Eigen::Vector2d((si + 0.5) / kSub - 0.5, (sj + 0.5) / kSub - 0.5));
        n += double(inside) / (kSub * kSub);
      }
    }
    return n * kCell * kCell;
  }
  /// Centres (along, height) of the cells whose latest observation showed mostly wall.
  std::vector<Eigen::Vector2d> intactCells() const {
    std::vector<Eigen::Vector2d> out;
    for (int j = 0; j < nh_; ++j) {
      for (int i = 0; i < na_; ++i) {
        const Cell& c = cells_[std::size_t(j) * na_ + i];
        if (c.stamp >= 0 && c.wall > c.hole) out.emplace_back(a0_ + (i + 0.5) * kCell, h0_ + (j + 0.5) * kCell);
      }
    }
    return out;
  }

 private:
  double a0_ = 0, h0_ = 0;
  int na_ = 0, nh_ = 0;
  std::vector<Cell> cells_;
};

change::Scan scanOf(const DepthImage& d, const CameraIntrinsics& c, const Pose& T_common_sensor) {
  change::Scan s;
  s.width = d.width;
  s.height = d.height;
  s.T_common_sensor = T_common_sensor;
  s.points.resize(std::size_t(d.width) * d.height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < d.height; ++v) {
    for (int u = 0; u < d.width; ++u) {
      s.points[std::size_t(v) * d.width + u] =
          d.at(u, v) ? pixelPoint(d, c, u, v).cast<float>() : Eigen::Vector3f(nan, nan, nan);
    }
  }
  return s;
}

double distanceToSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double L2 = ab.squaredNorm();
  const double t = L2 > 0 ? std::clamp((p - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

bool project(const CameraIntrinsics& c, const Eigen::Vector3d& p, double* u, double* v) {
  if (p.z() <= 0.05) return false;
  *u = c.fx * p.x() / p.z() + c.cx;
  *v = c.fy * p.y() / p.z() + c.cy;
  return true;
}
}  // namespace

void DemolitionParams::validate() const {
  const auto fail = [](const std::string& what) { throw ParameterError("autonomy::DemolitionParams: " + what); };
  if (!(brick_size_m.minCoeff() > 0)) fail("brick_size_m must be positive");
  if (!(max_wall_distance_m > 0.5)) fail("max_wall_distance_m must be > 0.5 (the Kinect's minimum range)");
  if (!(align_yaw_tol_deg > 0 && align_dist_tol_m > 0 && max_align_iterations > 0)) fail("alignment tolerances and iterations must be > 0");
  if (!(survey_margin > 0 && survey_margin <= 1)) fail("survey_margin must be in (0, 1]");
  if (!(max_wall_incidence_deg > 0 && max_wall_incidence_deg < 90 && max_wall_candidates >= 1)) {
    fail("max_wall_incidence_deg must be in (0, 90) and max_wall_candidates >= 1");
  }
  if (survey_tube_looks < 0) fail("survey_tube_looks must be >= 0");
  if (!(min_survey_standoff_m > 0 && max_survey_standoff_m >= min_survey_standoff_m)) fail("need 0 < min_survey_standoff_m <= max_survey_standoff_m");
  if (!(cluster_tolerance_m > 0 && min_cluster_points > 0 && subregion_width_m > 0)) fail("clustering parameters must be > 0");
  if (standoffs_m.empty()) fail("standoffs_m must not be empty");
  for (double s : standoffs_m) {
    if (!(s > 0.3)) fail("each standoff must be > 0.3 m");
  }
  for (double s : close_standoffs_m) {
    if (!(s > 0.3)) fail("each close standoff must be > 0.3 m");
  }
  if (approach_tilts_deg.empty()) fail("approach_tilts_deg must not be empty");
  for (double t : approach_tilts_deg) {
    if (!(std::abs(t) < 90)) fail("each approach tilt (approach_tilts_deg) must be in (-90, 90) deg");
  }
  if (approach_rolls_deg.empty()) fail("approach_rolls_deg must not be empty");
  if (!(unchecked_along_margin_m >= 0 && unchecked_along_margin_m <= 0.1)) fail("unchecked_along_margin_m must be in [0, 0.1]");
  if (!(resurvey_face_max_m >= 0 && resurvey_face_max_m <= 0.1 && resurvey_face_max_deg >= 0 && resurvey_face_max_deg <= 10))
    fail("resurvey_face_max_m must be in [0, 0.1] and resurvey_face_max_deg in [0, 10]");
  for (double r : approach_rolls_deg) {
    if (!(std::abs(r) <= 180)) fail("each approach roll (approach_rolls_deg) must be in [-180, 180] deg");
  }
  if (!(max_off_floor_m > 0 && max_off_floor_deg > 0)) fail("max_off_floor_m and max_off_floor_deg must be > 0");
  if (!(normal_error_m >= 0 && normal_error_m < 0.05)) fail("normal_error_m must be in [0, 0.05)");
  if (!(check_radius_m > 0 && intact_fraction > 0 && intact_fraction <= 1 && wall_band_m > 0)) fail("contact check parameters out of range");
  if (!(push_depth_m > 0 && push_depth_m < 0.2)) fail("push_depth_m must be in (0, 0.2)");
  if (planner_seed == 0 || planner_iterations == 0) fail("planner_seed and planner_iterations must be > 0");
  if (max_pushes < 0) fail("max_pushes must be >= 0");
  if (max_dead_reckoned < 0 || max_resurveys < 0) fail("max_dead_reckoned and max_resurveys must be >= 0");
  if (!(odometry_tolerance_m >= 0 && odometry_tolerance_fraction >= 0 && std::isfinite(odometry_tolerance_m) &&
        std::isfinite(odometry_tolerance_fraction)))
    fail("odometry_tolerance_m and odometry_tolerance_fraction must be finite and >= 0");
  if (max_degraded_retakes < 0 || max_degraded_retakes > 100) fail("max_degraded_retakes must be in [0, 100]");
  if (!(wide_view_margin_px < 200)) fail("wide_view_margin_px must be < 200 (negative: off)");
  if (!(tilt_view_margin_px < 200)) fail("tilt_view_margin_px must be < 200 (negative: off)");
  if (!(face_refit_threshold_m > 0 && std::isfinite(face_refit_threshold_m))) fail("face_refit_threshold_m must be > 0");
  tube_check_params.validate();
}

struct DemolitionLoop::Impl {
  RobotInterface& robot;
  DemolitionParams p;
  const GroundTruth* truth;
  std::function<void(const StepLog&)> callback;
  bool views = true;
  std::vector<robot::Capsule> designated;  // model frame
  std::vector<std::vector<Eigen::Vector3d>> no_go;  // model frame, on the wall's face
  std::vector<Eigen::Vector3d> waypoints;
  std::vector<std::string> rejected_input;  // Designated::rejected
  std::function<void(const Snapshot&)> on_survey;
  mutable std::vector<std::vector<std::pair<double, double>>> zones;  // per course: designatedZones()
  mutable bool zones_valid = false;

  Pose T_base_cam;               // the camera mount at tilt 0
  double tilt_pivot_m = 0;       // the tilt motor's axis under the optical centre
  // The camera's extrinsic when a snapshot was taken: the mount, turned by the tilt its sensor read.
  Pose mount(const Snapshot& s) const { return mountAt(s.camera_tilt_rad); }
  Pose mountAt(double tilt_rad) const { return T_base_cam * robot::kinectTiltMotion(tilt_rad, tilt_pivot_m); }
  double tilt_cmd = 0;       // the tilt last commanded
  bool tilt_moved = false;   // commanded since the last snapshot: the camera moved though the base did not
  Pose T_model_base_survey = Pose::Identity();  // where the survey was taken from
  // Ground truth only (logTruth): the model frame in the world, through the survey's true base pose.
  Pose T_world_model_truth = Pose::Identity();
  DemolitionReport* report = nullptr;  // run()'s, for the tube check's counters
  bool surveyed = false;                         // T_model_base_survey is set: the floor is known
  // The frame the propagator started on (the survey, a re-survey). Views with the camera tilted go to a
  // second propagator started on the same frame: their poses come from the base's and the tilt's, and their
  // registrations (a view of the wall's top and the room above it, or of its foot and the floor) must not
  // become the guess the next relocation's registration starts from.
  struct Reference {
    DepthImage depth;
    CameraIntrinsics camera;
    Pose odometry = Pose::Identity();
    double time_s = 0;
  } reference;
  std::optional<Propagator> tilt_prop;
  void startFrom(const DepthImage& ref, const Snapshot& s) {
    reference = Reference{ref, s.camera, s.odometry_camera, s.time_s};
    tilt_prop.reset();
  }
  Propagator& propagatorNow() {
    if (tilt_cmd == 0.0) return prop;
    if (!tilt_prop) {
      tilt_prop.emplace(makeParams(p));
      tilt_prop->process(reference.depth, reference.camera, reference.odometry, reference.time_s);
    }
    return *tilt_prop;
  }
  Propagator prop;   // refined: every frame to the survey
  WallFrame wf;                  // model frame = frame-0 camera (the survey)
  Plane plane0;
  std::vector<Cylinder> tubes;   // model frame
  std::vector<robot::Capsule> tube_capsules;  // the same tubes as capsules (set with them, at the survey)
  // ... with the tubes along the wall longer by unchecked_along_margin_m at each end: what the arm keeps
  // clear of while the pose's position along the wall is unchecked (along_checked).
  std::vector<robot::Capsule> tube_capsules_unchecked;
  // Whether the pose the robot works from had its position along the wall checked on the tubes (a tube
  // across the wall in view, onTubes), or is the survey's. A registration's error along the wall is what the
  // plane and the floor do not hold (registered up to 35 mm, dead-reckoned 39 mm, on the 1.0 x 0.6 m wall,
  // session 22).
  bool along_checked = true;
  const std::vector<robot::Capsule>& tubeObstacles() const {
    return along_checked ? tube_capsules : tube_capsules_unchecked;
  }
  std::vector<robot::Capsule> unexplained;  // model frame: obstacles no primitive explains (unexplainedObstacles)
  WallMap map;
  WallMap survey_map;  // what the survey saw: the demolished regions of the views are holes where it saw wall
  double wall_top_m = 0, wall_left_m = 0, wall_right_m = 0;
  std::optional<change::ProgressTracker> tracker;

  struct Frame {
    Snapshot snap;
    FrameResult result;
    Pose T_model_cam = Pose::Identity();
    // The base's pose when the base did not move since the frame it was found on: kept as it was, so that the
    // tilt sensor's noise (which the mount turns by) does not move the arm's world between pushes.
    std::optional<Pose> T_model_base;
    int stamp = 0;
    bool dead_reckoned = false;
    // Registration was lost and the odometry since the frame before disagrees with the moves commanded:
    // not a pose to dead-reckon on (see perceive).
    bool odometry_fault = false;
    std::size_t readings = 0;  // depth pixels with a reading
    double off_floor_m = 0, off_floor_deg = 0;  // see setMovedPose
  };
  Pose commanded = Pose::Identity();  // the base moves commanded since the last snapshot, composed
  // How far the pose may be off along the floor when it is dead-reckoned: the odometry's error bound summed
  // over the moves since the last registered frame (0 when registered). The obstacle clearances of the
  // contact checks and the planner grow by it, since that error moves the fitted tubes relative to the arm.
  double pose_margin_m = 0;
  // Readings of the last snapshot that was used: the yardstick for a dropped frame (see needsRetake).
  std::size_t good_readings = 0;
  int dead_reckoned_in_a_row = 0;
  Pose T_model_ref = Pose::Identity();  // the propagator's reference frame (the survey, or a re-survey) in the model
  int resurveys = 0;
  Frame last;
  std::optional<Frame> last_registered;  // the latest frame registered to the reference (resurvey's fallback)
  int stamps = 0;
  std::vector<std::pair<double, double>> failed;  // (along, height) of contacts whose push removed nothing
  std::vector<std::pair<double, double>> plan_failed;  // contacts the planner found no path to
  // Why each candidate contact of the current pass was not pushed (ContactCheck::status, "no_path" for a
  // planner failure): a run that ends "done" says what stopped it, which a robot team needs when the wall
  // still stands (all designated, all out of reach, all demolished are different problems).
  std::map<std::string, int> pass_rejections;
  // The last snapshot from a backed-off pose (wideStandoff), while no push has changed the wall since.
  std::optional<Frame> wide_frame;
  std::optional<Frame> subtask_anchor;  // the working pose's view after relocating to it (returnTo)

  Impl(RobotInterface& r, DemolitionParams params, const GroundTruth* t)
      : robot(r), p(std::move(params)), truth(t), prop(makeParams(p)) {
    p.validate();
    T_base_cam = robot.model().params().T_base_camera;
    tilt_pivot_m = robot.model().params().kinect_tilt_pivot_m;
  }
  static PropagatorParams makeParams(const DemolitionParams& p) {
    PropagatorParams pp = variantParams(p.variant);
    pp.setSeed(p.seed);
    return pp;
  }

  // ---- approach ----------------------------------------------------------------------------------------
  struct WallSeen {
    Plane plane_base;       // base frame
    double along_min = 0, along_max = 0, top = 0;  // wall extent in the base-frame wall coordinates
  };
  static DepthImage cropped(const DepthImage& depth, double max_m, double depth_scale) {
    DepthImage d = depth;
    const auto max_raw = static_cast<std::uint32_t>(max_m * depth_scale);
    for (auto& z : d.data) {
      if (z > max_raw) z = 0;
    }
    return d;
  }

  // The wall to work on is the nearest large plane facing the robot: the room's own walls stand behind it
  // and are larger in the image. Depth is cut at growing ranges, and the first range with a wall plane wins.
  std::optional<WallSeen> seeWall(const Snapshot& s) {
    for (double range = 1.4;; range = std::min(range + 0.4, p.max_wall_distance_m)) {
      if (auto w = seeWallWithin(s, range)) return w;
      if (range >= p.max_wall_distance_m) return std::nullopt;
    }
  }

  // The largest plane in range is not always the wall: turned 20 deg from a wall 2 m off, the robot sees a
  // room's side wall at grazing incidence nearer and larger (mock-up seed 20 turned 70 deg to it and never
  // aligned). A plane more than max_wall_incidence_deg off the heading is taken out of the image and the
  // plane fit tried again on what is left, up to max_wall_candidates times.
  std::optional<WallSeen> seeWallWithin(const Snapshot& s, double range) {
    DepthImage d = cropped(s.depth, range, s.camera.depth_scale);
    WallSeen w;
    FrameResult r;
    for (int candidate = 0;; ++candidate) {
      if (candidate >= p.max_wall_candidates) return std::nullopt;
      PropagatorParams pp = makeParams(p);
      Propagator single(pp);
      try {
        r = single.process(d, s.camera);
      } catch (const DataError&) {
        return std::nullopt;
      }
      w.plane_base = r.plane.transformed(mount(s));
      const Eigen::Vector3d n = w.plane_base.normal();
      if (std::atan2(std::abs(n.x()), std::abs(n.z())) <= p.max_wall_incidence_deg * kDeg) break;
      int left = 0;
      for (int v = 0; v < d.height; ++v) {
        for (int u = 0; u < d.width; ++u) {
          if (d.at(u, v) == 0) continue;
          if (std::abs(r.plane.signedDistance(pixelPoint(d, s.camera, u, v))) < 2 * p.wall_band_m) {
            d.at(u, v) = 0;
          } else {
            ++left;
          }
        }
      }
      if (left < 1000) return std::nullopt;
    }
    const WallFrame f(w.plane_base, Pose::Identity());
    std::vector<double> along, height;
    for (int v = 0; v < d.height; v += 2) {
      for (int u = 0; u < d.width; u += 2) {
        if (d.at(u, v) == 0 || r.labels.at(u, v) != kWall) continue;
        const Eigen::Vector3d q = mount(s) * pixelPoint(d, s.camera, u, v);
        // "Wall" labels everything behind the plane too (the background); the wall itself is on the plane.
        if (std::abs(w.plane_base.signedDistance(q)) > 2 * p.wall_band_m) continue;
        // The floor meets the plane along the wall's foot and across the room, and so may a room's side
        // wall: left out (the floor) and kept apart (what the floor no longer joins to the wall), the wall
        // is the largest connected part. Mock-up seed 30 stopped its approach 0.6 m off the wall's centre,
        // between it and the side wall, surveyed from there and had 11 collisions.
        if (f.height(q) < 0.015) continue;
        along.push_back(f.along(q));
        height.push_back(f.height(q));
      }
    }
    if (along.size() < 50) return std::nullopt;
    largestPart(along, height, 0.03);
    if (along.size() < 50) return std::nullopt;
    const auto pct = [](std::vector<double> v, double q) {
      std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(q * (v.size() - 1)), v.end());
      return v[std::size_t(q * (v.size() - 1))];
    };
    w.along_min = pct(along, 0.005);
    w.along_max = pct(along, 0.995);
    w.top = pct(height, 0.995);
    return w;
  }

  // Keeps the points (along, height) of the largest Euclidean cluster at `tolerance`.
  static void largestPart(std::vector<double>& along, std::vector<double>& height, double tolerance) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    for (std::size_t i = 0; i < along.size(); ++i) cloud->push_back(pcl::PointXYZ(float(along[i]), float(height[i]), 0.0f));
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(cloud);
    std::vector<pcl::PointIndices> clusters;
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
    ec.setClusterTolerance(tolerance);
    ec.setMinClusterSize(1);
    ec.setMaxClusterSize(int(cloud->size()));
    ec.setSearchMethod(tree);
    ec.setInputCloud(cloud);
    ec.extract(clusters);  // largest first
    if (clusters.empty()) return;
    std::vector<double> a, h;
    for (int i : clusters.front().indices) {
      a.push_back(along[std::size_t(i)]);
      h.push_back(height[std::size_t(i)]);
    }
    along.swap(a);
    height.swap(h);
  }

  double surveyStandoff(const WallSeen& w, const CameraIntrinsics& c) const {
    const double tan_h = (0.5 * c.width) / c.fx, tan_v = (0.5 * c.height) / c.fy;
    const double width = w.along_max - w.along_min;
    const double cam = std::max(width / (2 * tan_h * p.survey_margin), w.top / (2 * tan_v * p.survey_margin));
    return std::clamp(cam + T_base_cam.translation().z(), p.min_survey_standoff_m, p.max_survey_standoff_m);
  }

  bool approach(DemolitionReport& rep) {
    ApproachLog& log = rep.approach;
    // Search: turn in place (+1, -2, +3 ... steps) until a wall is in view within range.
    std::optional<WallSeen> w = seeWall(robot.snapshot());
    for (int k = 1; !w && k <= p.max_search_turns; ++k) {
      const double turn = (k % 2 ? 1 : -1) * k * p.search_step_deg * kDeg;
      robot.moveBase(0, 0, turn);
      ++log.search_turns;
      w = seeWall(robot.snapshot());
    }
    if (!w) {
      rep.status = "approach_failed";
      rep.message = "no wall plane within " + std::to_string(p.max_wall_distance_m) + " m after " +
                    std::to_string(log.search_turns) + " search turns";
      return false;
    }
    for (int it = 0; it < p.max_align_iterations; ++it) {
      ++log.iterations;
      const Snapshot s = robot.snapshot();
      if (it > 0) w = seeWall(s);
      if (!w) {
        rep.status = "approach_failed";
        rep.message = "lost the wall during the approach (iteration " + std::to_string(it) + ")";
        return false;
      }
      const WallFrame f(w->plane_base, Pose::Identity());
      const double standoff = surveyStandoff(*w, s.camera);
      const double centre = 0.5 * (w->along_min + w->along_max);
      const Pose target = f.basePose(centre, standoff);
      const Eigen::Vector3d inc = increment(Pose::Identity(), target);
      log.standoff_m = standoff;
      log.measured_error_m = std::hypot(inc.x(), inc.y());
      log.measured_error_deg = std::abs(inc.z()) / kDeg;
      if (std::abs(inc.y()) < p.align_dist_tol_m && std::abs(inc.z()) < p.align_yaw_tol_deg * kDeg &&
          std::abs(inc.x()) < 0.01) {
        if (truth) {
          const Plane tp = truth->trueWallPlane().transformed(truth->trueBase().inverse());
          const Eigen::Vector3d n = tp.normal();
          log.true_error_m = std::abs(tp.signedDistance(Eigen::Vector3d::Zero()) - standoff);
          log.true_error_deg = std::abs(std::atan2(-n.x(), -n.z())) / kDeg;
        }
        return true;
      }
      robot.moveBase(inc.x(), inc.y(), inc.z());
    }
    rep.status = "approach_failed";
    rep.message = "not aligned after " + std::to_string(p.max_align_iterations) + " iterations (error " +
                  std::to_string(log.measured_error_m) + " m, " + std::to_string(log.measured_error_deg) + " deg)";
    return false;
  }

  // ---- perception --------------------------------------------------------------------------------------
  // The tube check (landmarks.hpp) of a pose `T_model_cam` registration gave a moved frame: the pose, moved
  // along the wall when the tubes the survey fitted show it slid, or nothing when they contradict it and no
  // shift explains them. `what` names the registration in the report's events.
  // `refine`: with tube_check_params.refine_m > 0 (off by default) a consistent pose is refined along the
  // wall on the tubes too (registrations to the reference; not the same-pose pairs, whose poses are meant to
  // be their anchor's). `refused`: why, when it returns nothing.
  // `kept`: the caller has no better pose and keeps this one whatever the tubes say (a dead-reckoned one);
  // a contradiction is then logged as such, not as a refusal.
  std::optional<Pose> onTubes(const Frame& f, const Pose& T_model_cam, const char* what, bool refine,
                              std::string* refused = nullptr, bool kept = false) {
    along_checked = false;
    if (!p.tube_check || tube_capsules.empty() || !surveyed) return T_model_cam;
    // The pose as it would be used: on the survey's floor.
    const Pose T_used = levelled(f.snap, T_model_cam).T_model_cam;
    const TubeVerdict v =
        verifyOnTubes(f.snap.depth, f.snap.camera, T_used, tube_capsules, wf.e, p.tube_check_params, refine);
    along_checked = v.evidence && (v.consistent || v.relocalised);
    Pose shift = Pose::Identity();
    shift.translation() = -v.shift_m * wf.e;
    if (v.consistent) {
      if (v.refined && report) {
        ++report->tube_refined;
        report->tube_refine_abs_m.push_back(std::abs(v.shift_m));
      }
      return shift * T_model_cam;
    }
    char buf[320];
    if (v.relocalised) {
      std::snprintf(buf, sizeof buf,
                    "snapshot %d, %s: %d of %d samples on the tubes' axes saw past them; re-localised %.0f mm along "
                    "the wall on the tubes (%d of %d then)",
                    stamps, what, v.at_pose.contradict, v.at_pose.evaluable(), 1e3 * v.shift_m, v.at_shift.contradict,
                    v.at_shift.evaluable());
      if (report) ++report->tube_relocalised, report->tube_events.push_back(buf);
      return shift * T_model_cam;
    }
    std::snprintf(buf, sizeof buf,
                  "snapshot %d, %s: %d of %d samples on the tubes' axes saw past them and no shift along the wall "
                  "within %.0f mm explains them%s",
                  stamps, what, v.at_pose.contradict, v.at_pose.evaluable(), 1e3 * p.tube_check_params.search_m,
                  kept ? "; kept, as there is no other" : ": not a pose to work from");
    if (report) {
      if (!kept) ++report->tube_rejected;
      report->tube_events.push_back(buf);
    }
    if (refused) *refused = buf;
    return std::nullopt;
  }

  // A registration far off the floor the base drives on latched onto the wrong bricks: off by more than the
  // slide along the wall's vertical that base_on_floor takes out (logged up to 56 mm on the 1.0 x 0.6 m
  // wall), or tilted beyond what a flat floor and the mount allow. It is no pose to work from: on that
  // wall's seed 8 one was 118 mm up, and the re-survey two relocations later did not register. The frame is
  // then taken as lost (dead-reckoned, flagged, toward max_dead_reckoned), with why in its message.
  void rejectOffFloor(Frame& f) const {
    const Levelled probe = levelled(f.snap, T_model_ref * f.result.pose);
    if (probe.off_floor_m <= p.max_off_floor_m && probe.off_floor_deg <= p.max_off_floor_deg) return;
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "registration put the base %.0f mm and %.1f deg off the survey's floor (more than %.0f mm or %.1f "
                  "deg): not a pose to work from",
                  1e3 * probe.off_floor_m, probe.off_floor_deg, 1e3 * p.max_off_floor_m, p.max_off_floor_deg);
    f.result.status = FrameStatus::Lost;
    f.result.message = buf;
  }

  // A new snapshot and its pose in the model frame. After a push the base has not moved (odometry says so),
  // so the camera pose is the previous one: registering again would only add its noise to the diff. After a
  // relocation the pose comes from registration to the survey; if that is lost, from odometry since the last
  // registered frame (flagged), at most max_dead_reckoned times in a row.
  // `observe`: write the frame into the wall map. A wide view (wideStandoff) does not: the contact checks
  // read what the working poses saw, under their poses, and a wide view's pose may come from a pair.
  // `by_odometry`: a planned short move from a registered pose (closeIn): the pose comes from odometry
  // whatever registration says, and counts as registered if the pose it started from was.
  void perceive(Frame& f, bool moved, std::string* why, bool observe = true, bool by_odometry = false) {
    const Frame prev = f;
    f.snap = robot.snapshot();
    f.T_model_base.reset();
    f.odometry_fault = false;
    f.readings = readingsOf(f.snap.depth);
    f.result = propagatorNow().process(f.snap.depth, f.snap.camera, f.snap.odometry_camera, f.snap.time_s);
    f.dead_reckoned = false;
    if (moved && !by_odometry && surveyed && p.base_on_floor && f.result.status != FrameStatus::Lost) rejectOffFloor(f);
    std::optional<Pose> checked;
    std::string refused;  // why the tube check refused the registered pose
    if (!moved) {
      // The base stands where it stood. The camera too, unless the tilt motor moved it: then the base's pose
      // and the tilt the sensor reads now (the motor stops where it does, not at the command).
      f.T_model_base = baseEstimate(prev);
      f.T_model_cam = tilt_moved ? *f.T_model_base * mount(f.snap) : prev.T_model_cam;
      f.dead_reckoned = prev.dead_reckoned;
    } else if (f.result.status != FrameStatus::Lost && !by_odometry &&
               (checked = onTubes(f, T_model_ref * f.result.pose, "relocation", true, &refused))) {
      setMovedPose(f, *checked);
      pose_margin_m = 0;
      if (f.result.status == FrameStatus::Ok) last_registered = f;
    } else {
      if (!refused.empty()) {
        f.result.status = FrameStatus::Lost;
        f.result.message = refused;
      }
      if (!by_odometry) *why = f.result.message;
      setMovedPose(f, prev.T_model_cam * (prev.snap.odometry_camera.inverse() * f.snap.odometry_camera));
      if (!by_odometry) along_checked = false;  // a planned short move keeps what its start had
      f.dead_reckoned = !by_odometry || prev.dead_reckoned;
      // Dead reckoning trusts the odometry's increment; wheel odometry that jumped (a slipping wheel, an
      // encoder fault, a bump) is told by its disagreement with what was commanded, beyond the odometry's
      // own error (scale and slip grow with the path; a turn counts as its wheels' 0.3 m per rad arc).
      constexpr double kTurnArm_m = 0.3;  // the youBot's wheels' arc per radian of turn (half its diagonal)
      const auto length = [&](const Pose& m) {
        return std::max(m.translation().norm(), kTurnArm_m * Eigen::AngleAxisd(m.linear()).angle());
      };
      const Pose odo = (prev.snap.odometry_camera * mount(prev.snap).inverse()).inverse() *
                       (f.snap.odometry_camera * mount(f.snap).inverse());
      const double path = commanded.translation().norm() + kTurnArm_m * Eigen::AngleAxisd(commanded.linear()).angle();
      const double tol = p.odometry_tolerance_m + p.odometry_tolerance_fraction * path;
      const double off = length(commanded.inverse() * odo);
      // A planned move in: what it adds is the odometry's drift over it; the fixed part of tol is the fault
      // threshold (checked below), not an error it makes.
      pose_margin_m += by_odometry ? p.odometry_tolerance_fraction * path : tol;
      if (off > tol) {
        f.odometry_fault = true;
        *why += "; the odometry disagrees with the commanded move by " + std::to_string(int(std::lround(1e3 * off))) +
                " mm (more than " + std::to_string(int(std::lround(1e3 * tol))) + " mm): no pose to dead-reckon on";
      }
      // Where tubes across the wall are in view they measure a dead-reckoned pose's drift along the wall as
      // they do a registration's slide: held-out seed 25 of the 1.0 x 0.6 m wall (session 22) dead-reckoned
      // two sub-tasks 40 and 47 mm off along the wall with both its vertical tubes in view.
      if (!by_odometry && !f.odometry_fault) {
        if (const std::optional<Pose> T = onTubes(f, f.T_model_cam, "dead-reckoned pose", false, nullptr, true)) {
          setMovedPose(f, *T);
        }
      }
    }
    commanded = Pose::Identity();
    tilt_moved = false;
    f.stamp = stamps++;
    // A degraded frame's pose or view is suspect (a slide it re-localised, an occluder, blur), as is a pose
    // dead-reckoned on faulty odometry: the wall map, which every contact check reads, keeps what it had; the
    // retake (or the re-survey) observes instead.
    if (observe && f.result.status != FrameStatus::Degraded && !f.odometry_fault)
      map.observe(wf, f.snap.depth, f.snap.camera, f.T_model_cam, p.wall_band_m, f.stamp);
  }
  static std::size_t readingsOf(const DepthImage& d) {
    return static_cast<std::size_t>(std::count_if(d.data.begin(), d.data.end(), [](std::uint16_t r) { return r != 0; }));
  }
  // A snapshot to look at again: a degraded one (a slide the propagator re-localised, an occluder, blur), or
  // one with under half the readings of the last one used. A push takes a brick, a few per cent of the view,
  // so losing half is the sensor (a dropped or torn frame), and the diff would read its holes as demolition.
  // A lost one is not retaken: after a push the pose does not come from registration, which fails there for
  // a reason the same view repeats (the wall changed too much since the reference).
  bool torn(const Frame& f) const { return 2 * f.readings < good_readings; }
  bool needsRetake(const Frame& f) const { return f.result.status == FrameStatus::Degraded || torn(f); }
  // Retakes from where the robot stands (the camera settles, a person walks on, a whole frame follows a
  // dropped one; an odometry fault the propagator re-localised is gone from the next frame, which chains from
  // the corrected pose). Returns the number of retakes.
  int retakeIfNeeded(Frame& f, bool moved, std::string* why, bool observe = true, bool by_odometry = false) {
    int n = 0;
    while (n < p.max_degraded_retakes && needsRetake(f)) {
      ++n;
      perceive(f, moved, why, observe, by_odometry);
    }
    if (!torn(f)) good_readings = f.readings;
    return n;
  }
  Pose baseEstimate(const Frame& f) const { return f.T_model_base ? *f.T_model_base : f.T_model_cam * mount(f.snap).inverse(); }
  // Sets the camera pose of a frame whose base moved, with the base put back on the survey's floor
  // (base_on_floor): in the survey base's frame (x right, y down, z forward) the base keeps x, z and its
  // heading about y; y and the tilt about x and z are the survey's (0). Records how far off the floor it was.
  void setMovedPose(Frame& f, const Pose& T_model_cam) const {
    if (!surveyed) {  // the approach: no floor yet
      f.T_model_cam = T_model_cam;
      return;
    }
    const Levelled l = levelled(f.snap, T_model_cam);
    f.T_model_cam = l.T_model_cam;
    f.off_floor_m = l.off_floor_m;
    f.off_floor_deg = l.off_floor_deg;
  }
  // setMovedPose's pose for a snapshot (its mount: the tilt it read), and how far off the floor the given one
  // was; also for the checks that judge a pose before a frame takes it (rejectOffFloor, onTubes).
  struct Levelled {
    Pose T_model_cam;
    double off_floor_m = 0, off_floor_deg = 0;
  };
  Levelled levelled(const Snapshot& snap, const Pose& T_model_cam) const {
    Levelled l{T_model_cam};
    if (!surveyed) return l;
    const Pose T_survey_base = T_model_base_survey.inverse() * T_model_cam * mount(snap).inverse();
    const Eigen::Vector3d fwd = T_survey_base.linear().col(2);
    const double yaw = std::atan2(fwd.x(), fwd.z());
    Pose level = Pose::Identity();
    level.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
    level.translation() = Eigen::Vector3d(T_survey_base.translation().x(), 0.0, T_survey_base.translation().z());
    l.off_floor_m = std::abs(T_survey_base.translation().y());
    l.off_floor_deg = Eigen::AngleAxisd(level.linear().transpose() * T_survey_base.linear()).angle() / kDeg;
    if (p.base_on_floor) l.T_model_cam = T_model_base_survey * level * mount(snap);
    return l;
  }

  void survey(DemolitionReport& rep) {
    Frame f;
    f.snap = robot.snapshot();
    f.readings = good_readings = readingsOf(f.snap.depth);
    // The reference frame holds the wall and what is on it, not the room behind (see seeWall).
    const DepthImage ref = cropped(f.snap.depth, rep.approach.standoff_m + 0.5, f.snap.camera.depth_scale);
    f.result = prop.process(ref, f.snap.camera, f.snap.odometry_camera, f.snap.time_s);  // throws DataError
    startFrom(ref, f.snap);
    f.T_model_cam = Pose::Identity();
    plane0 = f.result.plane;
    const Plane base_plane = plane0.transformed(mount(f.snap));
    if (std::abs(base_plane.signedDistance(Eigen::Vector3d::Zero()) - rep.approach.standoff_m) > 0.03 ||
        std::abs(std::atan2(-base_plane.normal().x(), -base_plane.normal().z())) > 2 * kDeg) {
      throw DataError("the survey's wall plane is not the one the approach aligned to");
    }
    T_model_base_survey = mount(f.snap).inverse();
    if (truth) T_world_model_truth = truth->trueBase() * T_model_base_survey.inverse();
    surveyed = true;
    wf = WallFrame(plane0, T_model_base_survey);
    for (const Obstacle& o : prop.worldObstacles()) {
      if (o.type == Obstacle::Type::Cylinder) tubes.push_back(o.cylinder);
    }
    // One view's RANSAC does not always find a thin tube: on mock-up seeds 2, 11 and 26 the 1 cm conduit
    // above the wall's top courses was missed, stood in the plan as a row of unexplained voxels 1.2 cm
    // taller than the tube, and the course above it was left (93-95 % of the bricks). More looks from the
    // same pose, each with its own sensor noise and RANSAC draw, add the tubes the first did not find.
    for (int look = 0; look < p.survey_tube_looks; ++look) {
      const Snapshot more = robot.snapshot();
      PropagatorParams pp = makeParams(p);
      pp.setSeed(p.seed + std::uint64_t(look) + 1);
      Propagator single(pp);
      try {
        single.process(cropped(more.depth, rep.approach.standoff_m + 0.5, more.camera.depth_scale), more.camera);
      } catch (const DataError&) {
        continue;  // a bad look adds nothing; the survey's own frame stands
      }
      for (const Obstacle& o : single.worldObstacles()) {
        if (o.type != Obstacle::Type::Cylinder) continue;
        const robot::Capsule k = robot::capsuleOf(o.cylinder);
        // The same tube: parallel (within 20 deg) and its middle on the known one. Tubes that cross (a
        // vertical one in front of a horizontal one) are two.
        const bool known = std::any_of(tubes.begin(), tubes.end(), [&](const Cylinder& t) {
          const robot::Capsule e = robot::capsuleOf(t);
          const bool parallel = std::abs((k.b - k.a).normalized().dot((e.b - e.a).normalized())) > std::cos(20 * kDeg);
          return parallel && distanceToSegment(0.5 * (k.a + k.b), e.a, e.b) < k.radius + e.radius + 0.02;
        });
        if (!known) tubes.push_back(o.cylinder);
      }
    }
    for (const Cylinder& t : tubes) tube_capsules.push_back(robot::capsuleOf(t));
    tube_capsules_unchecked = tube_capsules;
    for (robot::Capsule& k : tube_capsules_unchecked) {
      const Eigen::Vector3d d = (k.b - k.a).normalized();
      if (std::abs(d.dot(wf.e)) < std::cos(45 * kDeg)) continue;  // across the wall: the check's own landmarks
      k.a -= p.unchecked_along_margin_m * d;
      k.b += p.unchecked_along_margin_m * d;
    }
    // The wall's extent and area: the convex hull of its points on the plane (tubes and their shadows inside
    // it still count as wall).
    std::vector<Eigen::Vector2d> pts;
    for (int v = 0; v < f.snap.depth.height; v += 2) {
      for (int u = 0; u < f.snap.depth.width; u += 2) {
        if (f.snap.depth.at(u, v) == 0 || f.result.labels.at(u, v) != kWall) continue;
        const Eigen::Vector3d q = pixelPoint(f.snap.depth, f.snap.camera, u, v);
        if (std::abs(plane0.signedDistance(q)) > 2 * p.wall_band_m) continue;
        // The floor meets the plane along the wall's foot and beyond its sides: leave out what lies on it,
        // and stand the wall on the floor instead.
        const double h = wf.height(q);
        if (h < 0.015) continue;
        pts.emplace_back(wf.along(q), h);
        if (h < 0.06) pts.emplace_back(wf.along(q), 0.0);
      }
    }
    const std::vector<Eigen::Vector2d> hull = convexHull(pts);
    std::vector<double> hs, as;
    for (const auto& q : pts) {
      hs.push_back(q.y());
      as.push_back(q.x());
    }
    std::sort(hs.begin(), hs.end());
    std::sort(as.begin(), as.end());
    wall_top_m = hs[std::size_t(0.995 * (hs.size() - 1))];
    wall_left_m = as[std::size_t(0.005 * (as.size() - 1))];
    wall_right_m = as[std::size_t(0.995 * (as.size() - 1))];
    map.reset(wall_left_m - 0.3, wall_right_m + 0.3, -0.05, wall_top_m + 0.2);
    unexplained = unexplainedObstacles(f);
    f.stamp = stamps++;
    map.observe(wf, f.snap.depth, f.snap.camera, f.T_model_cam, p.wall_band_m, f.stamp);
    survey_map = map;
    // The initial wall area: the cells inside the outline that the survey does not see through. Cells hidden
    // by a tube or its shadow count as wall (the tube is mounted on it); the gaps a running bond leaves at the
    // courses' ends, which show the room behind, do not.
    WallRegion outline;
    outline.polygon = hull;
    // Unseen cells count only near a tube: its body and its shadows (the projector's, 7.5 cm to the side of
    // the camera, and the depth edge's dropouts) are within a few cm of its footprint. Elsewhere an unseen
    // cell is a gap, such as the half bricks a running bond leaves out at the courses' ends.
    const auto hidden = [&](const Eigen::Vector2d& q) {
      const Eigen::Vector3d x = wf.point(q.x(), q.y());
      for (const Cylinder& t : tubes) {
        const Eigen::Vector3d h = 0.5 * t.length * t.direction.normalized();
        if (distanceToSegment(x, t.point - h, t.point + h) < t.radius + 0.04) return true;
      }
      // Obstacles no cylinder explains hide the wall as a tube does (seed 5 of the 1.0 x 0.6 m wall: two of
      // its three tubes unfitted, and the survey's area 5.7 % short without them).
      for (const robot::Capsule& k : unexplained) {
        if (distanceToSegment(x, k.a, k.b) < k.radius + 0.04) return true;
      }
      return false;
    };
    rep.wall_area_m2 = map.areaInside(outline, hidden);
    change::ProgressParams pp;
    tracker.emplace(plane0, pp);
    tracker->setInitial(scanOf(f.snap.depth, f.snap.camera, Pose::Identity()));
    last = std::move(f);
  }

  // What stands between the wall and the robot that no primitive explains: a pipe above the wall, a cable,
  // a beam, an object the obstacle fitting did not take (it fits tubes on the wall). The arm must keep clear
  // of it all the same, so the survey's readings there, away from the fitted tubes, the floor and the face,
  // become 2 cm voxels the planner avoids. Three readings a voxel: one flying pixel at a depth edge is not
  // an obstacle.
  std::vector<robot::Capsule> unexplainedObstacles(const Frame& f) const {
    constexpr double kVoxel = 0.02;
    const std::vector<robot::Capsule>& fitted = tube_capsules;
    std::map<std::array<int, 3>, std::pair<Eigen::Vector3d, int>> voxels;
    for (int v = 0; v < f.snap.depth.height; v += 2) {
      for (int u = 0; u < f.snap.depth.width; u += 2) {
        if (f.snap.depth.at(u, v) == 0) continue;
        const Eigen::Vector3d q = f.T_model_cam * pixelPoint(f.snap.depth, f.snap.camera, u, v);
        const double front = wf.front(q), h = wf.height(q), a = wf.along(q);
        // In front of the face beyond a protruding brick, over the floor, within the arm's reach of the wall.
        if (front < 0.02 || front > 0.6 || h < 0.03 || h > wall_top_m + 0.5) continue;
        if (a < wall_left_m - 0.5 || a > wall_right_m + 0.5) continue;
        if (std::any_of(fitted.begin(), fitted.end(), [&](const robot::Capsule& k) {
              return distanceToSegment(q, k.a, k.b) < k.radius + 0.02;
            }))
          continue;
        const std::array<int, 3> key{int(std::floor(q.x() / kVoxel)), int(std::floor(q.y() / kVoxel)),
                                     int(std::floor(q.z() / kVoxel))};
        auto [cell, added] = voxels.try_emplace(key, Eigen::Vector3d::Zero(), 0);  // Eigen does not zero itself
        cell->second.first += q;
        ++cell->second.second;
      }
    }
    std::vector<robot::Capsule> out;
    for (const auto& [key, cell] : voxels) {
      if (cell.second < 3) continue;
      const Eigen::Vector3d c = cell.first / cell.second;
      out.push_back(robot::Capsule{c, c, 0.5 * std::sqrt(3.0) * kVoxel});  // the voxel's circumscribed sphere
    }
    return out;
  }

  // ---- sub-tasks and contacts --------------------------------------------------------------------------
  struct Subtask {
    double a0, a1, standoff;
    std::vector<ContactCheck> contacts;
  };

  std::vector<double> rowHeights() const {
    std::vector<double> rows;
    const double H = p.brick_size_m.y();
    for (int k = 0; (k + 0.5) * H < wall_top_m + 0.25 * H; ++k) rows.push_back(std::max((k + 0.5) * H, p.min_contact_height_m));
    std::reverse(rows.begin(), rows.end());  // top to bottom
    return rows;
  }

  // The planner's world, base frame: the tubes found and designated, the wall's face, the floor.
  robot::Environment environment(const Pose& T_model_base) const {
    robot::Environment env;
    env.tubes = tubeObstacles();
    for (const auto& c : designated) env.tubes.push_back(c);
    for (const auto& c : unexplained) env.tubes.push_back(c);
    env.wall_planes.push_back(plane0);
    robot::Environment out = env.transformed(T_model_base.inverse());
    out.floor_planes.push_back(Plane(Eigen::Vector3d(0, -1, 0), 0.0));
    return out;
  }
  robot::CollisionChecker checker(const Pose& T_model_base) const {
    robot::Clearances c;
    c.obstacle_m = p.obstacle_clearance_m + pose_margin_m;
    return robot::CollisionChecker(robot.model(), environment(T_model_base), c);
  }

  planning::ArmPlannerParams plannerParams() const {
    planning::ArmPlannerParams pp;
    pp.seed = p.planner_seed;
    pp.max_iterations = p.planner_iterations;
    pp.push_depth_m = p.push_depth_m;
    // The push's depth plus the tool's section on the face at the steepest tilt (r + wall clearance over
    // cos 45 deg).
    pp.contact_exempt_m = p.push_depth_m + 0.04;
    return pp;
  }

  // Reachability of a contact from a base pose: the first tilt, and at it the first roll, whose approach has
  // collision-free goals.
  // A tilted push slides the tip along the wall as it goes in (push_depth x sin(tilt)) and its section on
  // the face is r / cos(tilt) high: the contact moves within its course so that the tool stays off the
  // courses below (tilted down) or above (tilted up); false if the course is too low for this tilt.
  bool tiltedContact(double along, double height, double tilt_deg, Eigen::Vector3d* point) const {
    const double H = p.brick_size_m.y(), r = robot.model().params().tool.radius_m;
    const double t = std::abs(tilt_deg) * kDeg;
    const int course = int(std::floor(height / H));
    const double bottom = course * H, top = (course + 1) * H, margin = 0.003;
    const double section = r / std::cos(t), slide = p.push_depth_m * std::sin(t);
    // The tool goes in along a line fixed in the base frame: a wall nearer than the pose says by e meets it
    // e tan(tilt) early, toward the course the tool comes from (below when tilted up), 1:1 at 45 deg. On the
    // side it slides toward, the tip ends where it would have (less deep), inside the slide's bound.
    const double err = (p.normal_error_m + pose_margin_m) * std::tan(t);
    double h = height;
    // The courses next to this one bound the tool only where the latest snapshot still shows them.
    // Sampled across the tool's width: a brick beside the contact's column still bounds the tool's section.
    const auto standing = [&](double height) {
      return intact(along - r, height) || intact(along, height) || intact(along + r, height);
    };
    const bool below = course > 0 && standing(bottom - 0.5 * H);
    const bool above = standing(top + 0.5 * H);
    if (tilt_deg > 0 && below) h = std::max(h, bottom + slide + section + margin);
    if (tilt_deg < 0 && above) h = std::min(h, top - slide - section - margin);
    if (tilt_deg < 0 && below && !above) h = std::max(h, bottom + section + margin + err);
    if (tilt_deg > 0 && above && !below) h = std::min(h, top - section - margin - err);
    if (below && h - section - (tilt_deg > 0 ? slide : err) < bottom - 1e-9) return false;
    if (above && h + section + (tilt_deg < 0 ? slide : err) > top + 1e-9) return false;
    if (!above && h + section > top + 0.01) return false;
    *point = wf.point(along, h);
    return true;
  }

  // The first (tilt, height in the course) whose contact is clear of every primitive and whose approach has
  // collision-free goals. Heights other than the nominal one are tried only where it is too close to an
  // obstacle (a tube along the course below or above). `near` tells why nothing was found.
  // Wall may stand around (along, height): the last snapshot that saw the place showed wall there, or none
  // ever saw it (behind a tube), which is taken as standing. Bricks do not come back, so a hole seen once
  // stays a hole when a later snapshot has it in the projector's shadow.
  bool intact(double along, double height) const {
    const auto [w, h] = map.counts(along, height, 0.25 * p.brick_size_m.y(), -1);
    return w + h < p.min_observed_points || double(w) >= p.intact_fraction * double(w + h);
  }

  std::optional<planning::ArmQuery> reach(const planning::ArmPlanner& planner, const Pose& T_model_base,
                                          const ContactCheck& c, double* tilt_deg, Eigen::Vector3d* used,
                                          bool* near = nullptr, bool* designated_only = nullptr) const {
    const Pose T_base_model = T_model_base.inverse();
    const double dh = 0.5 * p.brick_size_m.y() - robot.model().params().tool.radius_m - 0.003;
    bool any_clear = false, any_designated = false;
    planning::ArmQuery q;
    for (double tilt : p.approach_tilts_deg) {
      for (double roll : p.approach_rolls_deg) {
        q.roll_rad = roll * kDeg;
        for (double off : {0.0, dh, -dh}) {
          if (off != 0.0 && dh <= 0) continue;
          Eigen::Vector3d contact;
          if (!tiltedContact(c.along_m, c.height_m + off, tilt, &contact)) continue;
          const Near n = nearObstacle(contact);
          if (n == kObstacleNear) continue;
          if (n == kDesignatedNear || designatedZone(contact, tilt)) {
            any_designated = true;
            continue;
          }
          any_clear = true;
          q.contact = T_base_model * contact;
          const Eigen::Vector3d a = std::cos(tilt * kDeg) * (-wf.n) + std::sin(tilt * kDeg) * (-wf.u);
          double dev = 0;
          q.approach = robot.model().projectApproach(q.contact, T_base_model.linear() * a, q.roll_rad, &dev);
          if (q.approach.isZero() || dev > std::hypot(p.max_approach_deviation_deg, tilt) * kDeg + 1e-9) break;
          int ik_solutions = 0;
          if (!planner.goals(q, &ik_solutions).empty()) {
            *tilt_deg = tilt;
            if (used) *used = contact;
            return q;
          }
          // Beyond the arm at this tilt: other heights of it would be too. In reach but every solution blocked
          // (the tool's body against the clearance of a tube along the next course, which the contact point
          // itself clears): a height lower or higher in the course may pass. Taking that for out of reach left
          // whole courses next to a horizontal tube standing (the 1.0 x 0.6 m wall, seed 16: course 7 under
          // one, 6 bricks; seed 8: the bottom course under one, 6 bricks).
          if (ik_solutions == 0) break;
        }
      }
    }
    if (near) *near = !any_clear;
    if (designated_only) *designated_only = !any_clear && any_designated;
    return std::nullopt;
  }

  // Issue 8: a designated primitive may lie behind every brick its footprint on the face touches, and the
  // loop knows the masonry unit and the courses' heights but not where a course's joints are: the brick that
  // holds a tube's end may reach a whole unit beyond it. Per course, the along-wall extent of each designated
  // footprint (tubes with their radius, no-go polygons) in that course's band.
  const std::vector<std::vector<std::pair<double, double>>>& designatedZones() const {
    if (zones_valid) return zones;
    const double H = p.brick_size_m.y();
    const int courses = std::max(1, int(std::ceil((wall_top_m + H) / H)));
    zones.assign(std::size_t(courses), {});
    for (int k = 0; k < courses; ++k) {
      const double b0 = k * H, b1 = (k + 1) * H;
      for (const robot::Capsule& c : designated) {
        const Eigen::Vector2d A(wf.along(c.a), wf.height(c.a)), B(wf.along(c.b), wf.height(c.b));
        const int n = std::max(2, int(std::ceil((B - A).norm() / 0.002)));
        double lo = 1e9, hi = -1e9;
        for (int i = 0; i <= n; ++i) {
          const Eigen::Vector2d q = A + (B - A) * (double(i) / n);
          const double dh = std::max({b0 - q.y(), 0.0, q.y() - b1});
          if (dh >= c.radius) continue;
          const double half = std::sqrt(c.radius * c.radius - dh * dh);
          lo = std::min(lo, q.x() - half);
          hi = std::max(hi, q.x() + half);
        }
        if (lo <= hi) zones[std::size_t(k)].emplace_back(lo, hi);
      }
      for (const auto& poly : no_go) {
        // The polygon clipped to the course's band (Sutherland-Hodgman on its two edges).
        std::vector<Eigen::Vector2d> pts;
        for (const auto& v : poly) pts.emplace_back(wf.along(v), wf.height(v));
        for (int side = 0; side < 2 && !pts.empty(); ++side) {
          const auto inside = [&](const Eigen::Vector2d& q) { return side == 0 ? q.y() >= b0 : q.y() <= b1; };
          const double edge = side == 0 ? b0 : b1;
          std::vector<Eigen::Vector2d> out;
          for (std::size_t i = 0; i < pts.size(); ++i) {
            const Eigen::Vector2d& P = pts[i];
            const Eigen::Vector2d& Q = pts[(i + 1) % pts.size()];
            if (inside(P)) out.push_back(P);
            if (inside(P) != inside(Q)) out.push_back(P + (Q - P) * ((edge - P.y()) / (Q.y() - P.y())));
          }
          pts = std::move(out);
        }
        if (pts.empty()) continue;
        double lo = 1e9, hi = -1e9;
        for (const auto& q : pts) {
          lo = std::min(lo, q.x());
          hi = std::max(hi, q.x());
        }
        zones[std::size_t(k)].emplace_back(lo, hi);
      }
    }
    zones_valid = true;
    return zones;
  }

  // Issue 8, item 7: a designated primitive must lie on the surveyed wall: within its extent (2 cm: the
  // supervisor's way-points are well inside it) and on its plane (a tube's axis up to a brick's depth behind
  // the face, a no-go polygon within 3 cm of it). Returns one message per primitive that is not.
  std::vector<std::string> validateDesignated() const {
    std::vector<std::string> bad;
    for (const std::string& r : rejected_input) bad.push_back("designation sequence refused: " + r);
    const double tol = 0.02;
    const auto mm = [](double v) { return std::to_string(int(std::lround(1000 * v))); };
    const auto place = [&](const Eigen::Vector3d& q, double front_min, double front_max) -> std::string {
      const double a = wf.along(q), h = wf.height(q), f = wf.front(q);
      const std::string at = "(along " + mm(a) + " mm, height " + mm(h) + " mm, " + mm(-f) + " mm behind the face)";
      if (!std::isfinite(a + h + f)) return "is not a finite point";
      if (a < wall_left_m - tol || a > wall_right_m + tol || h < -tol || h > wall_top_m + tol) {
        return at + " is outside the surveyed wall (along " + mm(wall_left_m) + ".." + mm(wall_right_m) +
               " mm, height 0.." + mm(wall_top_m) + " mm)";
      }
      if (f < front_min || f > front_max) return at + " is off the wall's plane";
      return {};
    };
    for (std::size_t i = 0; i < designated.size(); ++i) {
      const robot::Capsule& c = designated[i];
      const std::string what = "designated walled-in tube segment " + std::to_string(i);
      if (!(c.radius > 0)) bad.push_back(what + ": radius " + std::to_string(c.radius) + " m is not positive");
      for (const Eigen::Vector3d* q : {&c.a, &c.b}) {
        const std::string why = place(*q, -(p.brick_size_m.z() + tol), tol);
        if (!why.empty()) {
          bad.push_back(what + ": its end " + why);
          break;
        }
      }
    }
    for (std::size_t i = 0; i < no_go.size(); ++i) {
      const std::string what = "designated no-go region " + std::to_string(i);
      if (no_go[i].size() < 3) {
        bad.push_back(what + ": " + std::to_string(no_go[i].size()) + " corners, a region needs 3");
        continue;
      }
      for (std::size_t k = 0; k < no_go[i].size(); ++k) {
        const std::string why = place(no_go[i][k], -0.03, 0.03);
        if (!why.empty()) {
          bad.push_back(what + ": corner " + std::to_string(k) + " " + why);
          break;
        }
      }
    }
    return bad;
  }

  // Whether the tool, pushing at `contact` with `tilt_deg`, may enter a brick a designated primitive lies
  // behind: its footprint on the face (the section r / cos(tilt) high, plus the slide of a tilted push) must
  // be a brick's width clear of every designated extent in each course it overlaps.
  bool designatedZone(const Eigen::Vector3d& contact, double tilt_deg) const {
    if (designated.empty() && no_go.empty()) return false;
    const double H = p.brick_size_m.y(), W = p.brick_size_m.x(), r = robot.model().params().tool.radius_m;
    const double t = std::abs(tilt_deg) * kDeg, section = r / std::cos(t), slide = p.push_depth_m * std::sin(t);
    const double m = 0.003;  // the simulator's contact tolerance and a little more
    const double a = wf.along(contact), h = wf.height(contact);
    const double a0 = a - r - m, a1 = a + r + m;
    const double h0 = h - section - (tilt_deg > 0 ? slide : 0.0) - m, h1 = h + section + (tilt_deg < 0 ? slide : 0.0) + m;
    const auto& z = designatedZones();
    for (int k = std::max(0, int(std::floor(h0 / H))); k <= int(std::floor(h1 / H)) && k < int(z.size()); ++k) {
      for (const auto& [lo, hi] : z[std::size_t(k)]) {
        if (a1 > lo - W && a0 < hi + W) return true;
      }
    }
    return false;
  }

  // Within the tool's radius plus the clearance of a fitted tube or an unexplained reading (kObstacle), else
  // of a designated primitive only (kDesignated): the run's reasons tell a supervisor's constraint apart.
  enum Near { kClear, kObstacleNear, kDesignatedNear };
  Near nearObstacle(const Eigen::Vector3d& c) const {
    const double r = robot.model().params().tool.radius_m + p.obstacle_clearance_m + pose_margin_m;
    const auto near = [&](const robot::Capsule& k) { return distanceToSegment(c, k.a, k.b) - k.radius < r; };
    if (std::any_of(tubeObstacles().begin(), tubeObstacles().end(), near) ||
        std::any_of(unexplained.begin(), unexplained.end(), near)) {
      return kObstacleNear;
    }
    return std::any_of(designated.begin(), designated.end(), near) ? kDesignatedNear : kClear;
  }


  // What the latest snapshot says about the wall at a contact: "unobserved", "demolished", "gap" (a hole the
  // survey saw too), or null (intact).
  const char* observedStatus(const ContactCheck& c) const {
    const auto [w, h] = map.counts(c.along_m, c.height_m, p.check_radius_m, last.stamp);
    if (w + h < p.min_observed_points) return "unobserved";
    if (double(w) < p.intact_fraction * double(w + h)) {
      // A hole the survey saw too is no brick that came down: the gap a running bond leaves at a course's end.
      const auto [sw, sh] = survey_map.counts(c.along_m, c.height_m, p.check_radius_m, -1);
      if (sw + sh >= p.min_observed_points && double(sw) < p.intact_fraction * double(sw + sh)) return "gap";
      return "demolished";
    }
    return nullptr;
  }

  // A push that removed nothing hit a brick that does not move (held by a tube's clamps): the contacts on
  // the same brick, within half a unit along its course, are not tried again; nor is a contact the planner
  // found no path to.
  const char* triedBefore(double along, double height) const {
    for (const auto& f : plan_failed) {
      if (std::abs(f.first - along) < 1e-6 && std::abs(f.second - height) < 0.5 * p.brick_size_m.y()) return "no_path_before";
    }
    for (const auto& f : failed) {
      if (std::abs(f.first - along) < 0.5 * p.brick_size_m.x() - 1e-6 && std::abs(f.second - height) < 0.5 * p.brick_size_m.y())
        return "failed_before";
    }
    return nullptr;
  }

  // Validates one contact against the latest snapshot (item 4); fills status and tilt.
  std::optional<planning::ArmQuery> check(ContactCheck& c, const planning::ArmPlanner& planner, const Pose& T_model_base) {
    if (const char* tried = triedBefore(c.along_m, c.height_m)) {
      c.status = tried;
      return std::nullopt;
    }
    if (const char* seen = observedStatus(c)) {
      c.status = seen;
      return std::nullopt;
    }
    double tilt = 0;
    Eigen::Vector3d used;
    bool near = false, designated_only = false;
    auto q = reach(planner, T_model_base, c, &tilt, &used, &near, &designated_only);
    if (!q) {
      c.status = near ? (designated_only ? "designated" : "obstacle") : "unreachable";
      return std::nullopt;
    }
    c.status = "ok";
    c.tilt_deg = tilt;
    c.roll_deg = q->roll_rad / kDeg;
    c.point = used;
    c.height_m = wf.height(used);
    return q;
  }

  // High level (item 3): Euclidean clusters of the remaining wall, split into sub-regions one base pose
  // covers, each with the farthest standoff from which its contacts (top to bottom) are reachable.
  std::vector<Subtask> plan(double current_along) {
    // Reach from the sub-tasks' poses is judged with the error a registered relocation has (none), not the
    // pose the robot stands at now: after a dead-reckoned relocation its odometry bound (5.7 cm on mock-up
    // seed 19) put every contact near a tube out of reach from everywhere, and the run ended done with 15
    // bricks standing. Each contact is checked again, with the pose's error then, before it is used.
    const double margin_now = pose_margin_m;
    const bool checked_now = along_checked;
    pose_margin_m = 0;
    along_checked = true;
    struct Restore {
      double& m;
      double v;
      bool& c;
      bool w;
      ~Restore() { m = v, c = w; }
    } restore{pose_margin_m, margin_now, along_checked, checked_now};
    const std::vector<Eigen::Vector2d> cells = map.intactCells();
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& c : cells) {
      if (c.x() < wall_left_m - 0.01 || c.x() > wall_right_m + 0.01 || c.y() > wall_top_m + 0.01) continue;
      cloud->push_back(pcl::PointXYZ(float(c.x()), float(c.y()), 0.0f));
    }
    std::vector<Subtask> out;
    if (cloud->size() < std::size_t(p.min_cluster_points)) return out;
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(cloud);
    std::vector<pcl::PointIndices> clusters;
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
    ec.setClusterTolerance(std::max(p.cluster_tolerance_m, 1.5 * WallMap::kCell));
    ec.setMinClusterSize(p.min_cluster_points);
    ec.setSearchMethod(tree);
    ec.setInputCloud(cloud);
    ec.extract(clusters);
    std::vector<std::pair<double, double>> ranges;
    for (const auto& c : clusters) {
      double a0 = 1e9, a1 = -1e9;
      for (int i : c.indices) {
        a0 = std::min(a0, double((*cloud)[i].x));
        a1 = std::max(a1, double((*cloud)[i].x));
      }
      const int parts = std::max(1, int(std::ceil((a1 - a0) / p.subregion_width_m)));
      for (int k = 0; k < parts; ++k) ranges.emplace_back(a0 + (a1 - a0) * k / parts, a0 + (a1 - a0) * (k + 1) / parts);
    }
    const std::vector<double> rows = rowHeights();
    const double col = 0.25 * p.brick_size_m.x();
    for (const auto& [a0, a1] : ranges) {
      // Contacts of the sub-region, top to bottom, each row left to right.
      std::vector<ContactCheck> contacts;
      for (double h : rows) {
        for (double a = std::ceil(a0 / col) * col; a <= a1 + 1e-9; a += col) {
          // Known gone (bricks do not come back) or tried before: no reason to drive there. Late in the task
          // these were most of a pass, and each relocation to a sub-task of them risked the tracking.
          if (!intact(a, h) || triedBefore(a, h)) continue;
          ContactCheck c;
          c.along_m = a;
          c.height_m = h;
          c.point = wf.point(a, h);
          contacts.push_back(c);
        }
      }
      // One base pose per standoff that is needed: the standoff reaching the most contacts (the farthest
      // on ties: the camera sees more), then the same for the contacts it leaves, top to bottom in each.
      const double centre = 0.5 * (a0 + a1);
      std::vector<double> standoffs = p.standoffs_m;
      standoffs.insert(standoffs.end(), p.close_standoffs_m.begin(), p.close_standoffs_m.end());
      std::vector<std::vector<bool>> ok(standoffs.size(), std::vector<bool>(contacts.size(), false));
      // Per contact: kept off by an obstacle (or only by designated zones) from every standoff.
      std::vector<bool> all_near(contacts.size(), true), all_designated(contacts.size(), true);
      for (std::size_t k = 0; k < standoffs.size(); ++k) {
        const Pose base = wf.basePose(centre, standoffs[k]);
        const robot::CollisionChecker checker = this->checker(base);
        const planning::ArmPlanner planner(checker, plannerParams());
        for (std::size_t n = 0; n < contacts.size(); ++n) {
          double tilt = 0;
          bool near = false, designated_only = false;
          ok[k][n] = reach(planner, base, contacts[n], &tilt, nullptr, &near, &designated_only).has_value();
          all_near[n] = all_near[n] && !ok[k][n] && near;
          all_designated[n] = all_designated[n] && !ok[k][n] && designated_only;
        }
      }
      for (std::size_t n = 0; n < contacts.size(); ++n) {
        if (std::any_of(ok.begin(), ok.end(), [n](const std::vector<bool>& o) { return bool(o[n]); })) continue;
        const char* seen = observedStatus(contacts[n]);
        ++pass_rejections[seen ? seen : all_designated[n] ? "designated" : all_near[n] ? "obstacle" : "unreachable"];
      }
      std::vector<bool> left(contacts.size(), true);
      for (;;) {
        // The close standoffs only for what none of the others reaches.
        std::size_t best_k = 0, best_n = 0;
        for (std::size_t k = 0; k < standoffs.size(); ++k) {
          if (k == p.standoffs_m.size() && best_n > 0) break;
          std::size_t n = 0;
          for (std::size_t i = 0; i < contacts.size(); ++i) n += left[i] && ok[k][i];
          if (n > best_n) {
            best_n = n;
            best_k = k;
          }
        }
        if (best_n == 0) break;  // the rest is out of reach from every standoff
        Subtask t{a0, a1, standoffs[best_k], {}};
        for (std::size_t i = 0; i < contacts.size(); ++i) {
          if (left[i] && ok[best_k][i]) {
            t.contacts.push_back(contacts[i]);
            left[i] = false;
          }
        }
        out.push_back(std::move(t));
      }
    }
    // Order: the nearest sub-region first, then always the nearest remaining (short base travel); parts of
    // one sub-region stay in their top-to-bottom order.
    std::vector<Subtask> ordered;
    std::vector<bool> used(out.size(), false);
    double at = current_along;
    for (std::size_t k = 0; k < out.size(); ++k) {
      std::size_t best = out.size();
      double bd = 1e9;
      for (std::size_t i = 0; i < out.size(); ++i) {
        if (used[i]) continue;
        bool first_of_region = true;
        for (std::size_t j = 0; j < i; ++j) {
          if (!used[j] && out[j].a0 == out[i].a0) first_of_region = false;
        }
        const double d = std::abs(0.5 * (out[i].a0 + out[i].a1) - at);
        if (first_of_region && d < bd) {
          bd = d;
          best = i;
        }
      }
      used[best] = true;
      at = 0.5 * (out[best].a0 + out[best].a1);
      ordered.push_back(out[best]);
    }
    return ordered;
  }

  // ---- front view --------------------------------------------------------------------------------------
  // A reading `q` (model frame) behind the face, seen where the survey saw wall: the ray crosses the face
  // inside a region a push removed.
  bool seenThroughDemolished(const Frame& f, const Eigen::Vector3d& q) const {
    if (wf.front(q) >= -p.wall_band_m) return false;
    const Eigen::Vector3d x = wf.crossing(f.T_model_cam.translation(), q);
    const WallMap::Cell* was = survey_map.at(wf.along(x), wf.height(x));
    return was && was->stamp >= 0 && was->wall > was->hole;
  }

  Designated designatedNow() const { return Designated{designated, no_go, waypoints, rejected_input}; }

  // The world model for the 3D page (SceneSnapshot).
  SceneSnapshot scene(const Frame& f, const ContactCheck* pushed) const {
    SceneSnapshot s;
    const CameraIntrinsics& c = f.snap.camera;
    s.labelled = !f.result.labels.empty() && f.result.status != FrameStatus::Lost;
    // A frame the propagator lost has no labels of its own, but the loop works on its pose (odometry since
    // the last registered frame) and so can the page: the survey's wall plane labels it, with a band wide
    // enough for that pose's error (the odometry bound pose_margin_m, at least 2 cm).
    const bool by_plane = !s.labelled && f.dead_reckoned && !f.odometry_fault;
    const double band = std::max(2 * p.wall_band_m, pose_margin_m);
    // In front of the face and at a fitted tube (within its radius plus the band), or clearly in front of the
    // face: an obstacle; on the face: wall.
    const auto planeLabel = [&](const Eigen::Vector3d& q) {
      const double a = wf.along(q), h = wf.height(q), d = wf.front(q);
      const bool on = a > wall_left_m - band && a < wall_right_m + band && h > 0.015 && h < wall_top_m + band;
      if (!on || d >= 0.3) return std::uint8_t(kOther);
      const auto atTube = [&](const robot::Capsule& k) { return distanceToSegment(q, k.a, k.b) - k.radius < band; };
      if (d > 0.01 && std::any_of(tube_capsules.begin(), tube_capsules.end(), atTube)) return std::uint8_t(kObstacle);
      if (std::abs(d) <= band) return std::uint8_t(kWall);
      return std::uint8_t(d > band ? kObstacle : kOther);
    };
    s.labels_from_plane = by_plane;
    s.labelled = s.labelled || by_plane;
    constexpr int kStride = 4;
    for (int v = 0; v < f.snap.depth.height; v += kStride) {
      for (int u = 0; u < f.snap.depth.width; u += kStride) {
        if (f.snap.depth.at(u, v) == 0) continue;
        const Eigen::Vector3d q = f.T_model_cam * pixelPoint(f.snap.depth, c, u, v);
        std::uint8_t l = by_plane ? planeLabel(q) : s.labelled ? f.result.labels.at(u, v) : std::uint8_t(kOther);
        if (l == kNoReading) l = kOther;
        if (l != kObstacle && seenThroughDemolished(f, q)) l = SceneSnapshot::kDemolished;
        s.points.push_back(q.cast<float>());
        s.labels.push_back(l);
      }
    }
    s.wall = {wf.point(wall_left_m, 0), wf.point(wall_right_m, 0), wf.point(wall_right_m, wall_top_m),
              wf.point(wall_left_m, wall_top_m)};
    s.wall_normal = wf.n;
    s.tubes = tubes;
    s.designated = designatedNow();
    s.unexplained = unexplained;
    s.camera = f.T_model_cam;
    if (pushed) s.pushed = pushed->point;
    return s;
  }

  RgbImage view(const Frame& f, const std::vector<ContactCheck>& checked, const ContactCheck* pushed,
                const std::string& banner) const {
    const CameraIntrinsics& c = f.snap.camera;
    RgbImage img = f.snap.rgb.empty() ? RgbImage(c.width, c.height, 3, 90) : f.snap.rgb;
    const Pose T_cam_model = f.T_model_cam.inverse();
    for (int v = 0; v < img.height; ++v) {
      for (int u = 0; u < img.width; ++u) {
        // A frame the propagator lost has no labels worth showing (its pose came from odometry).
        const bool labelled = !f.result.labels.empty() && f.result.status != FrameStatus::Lost;
        const std::uint8_t l = labelled ? f.result.labels.at(u, v) : 0;
        if (l == kObstacle) io::blendPixel(img, u, v, {40, 200, 60}, 0.45);
        if (f.snap.depth.at(u, v) == 0) continue;
        if (seenThroughDemolished(f, f.T_model_cam * pixelPoint(f.snap.depth, c, u, v))) {
          io::blendPixel(img, u, v, {230, 40, 40}, 0.45);  // demolished: the wall's extent seen through
        }
      }
    }
    const auto draw3d = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, io::Rgb col, double thick) {
      double u0, v0, u1, v1;
      if (project(c, T_cam_model * a, &u0, &v0) && project(c, T_cam_model * b, &u1, &v1)) {
        io::drawLine(img, u0, v0, u1, v1, col, thick);
      }
    };
    for (const Cylinder& t : tubes) {
      const Eigen::Vector3d h = 0.5 * t.length * t.direction.normalized();
      const double px = c.fx * t.radius / std::max(0.3, (T_cam_model * t.point).z());
      draw3d(t.point - h, t.point + h, {20, 120, 255}, std::max(2.0, 2 * px));
    }
    for (const robot::Capsule& k : unexplained) {
      double u, v;
      if (project(c, T_cam_model * k.a, &u, &v)) io::drawCircle(img, u, v, 2.5, {255, 140, 0});
    }
    // Designated (issue 8): no-go regions hatched, walled-in tubes at their designated width, way-points
    // numbered in the order they were made.
    const io::Rgb magenta{255, 0, 255};
    for (const auto& poly : no_go) {
      std::vector<Eigen::Vector2d> px;
      for (const auto& q : poly) {
        double u, v;
        if (project(c, T_cam_model * q, &u, &v)) px.emplace_back(u, v);
      }
      if (px.size() != poly.size() || px.size() < 3) continue;
      Eigen::Vector2d lo = px[0], hi = px[0];
      for (const auto& q : px) {
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
      }
      for (int v = std::max(0, int(lo.y())); v <= std::min(img.height - 1, int(hi.y()) + 1); ++v) {
        for (int u = std::max(0, int(lo.x())); u <= std::min(img.width - 1, int(hi.x()) + 1); ++u) {
          bool inside = false;
          for (std::size_t i = 0, j = px.size() - 1; i < px.size(); j = i++) {
            if ((px[i].y() > v) != (px[j].y() > v) &&
                u < (px[j].x() - px[i].x()) * (v - px[i].y()) / (px[j].y() - px[i].y()) + px[i].x()) inside = !inside;
          }
          if (inside) io::blendPixel(img, u, v, magenta, (u + v) % 8 < 3 ? 0.7 : 0.15);
        }
      }
      for (std::size_t i = 0; i < px.size(); ++i) {
        const auto& a = px[i];
        const auto& b = px[(i + 1) % px.size()];
        io::drawLine(img, a.x(), a.y(), b.x(), b.y(), magenta, 2.0);
      }
    }
    for (const auto& k : designated) {
      const double z = std::max(0.3, (T_cam_model * (0.5 * (k.a + k.b))).z());
      draw3d(k.a, k.b, magenta, std::max(3.0, 2 * c.fx * k.radius / z));
      draw3d(k.a, k.b, {255, 255, 255}, 1.0);
    }
    for (std::size_t i = 0; i < waypoints.size(); ++i) {
      double u, v;
      if (!project(c, T_cam_model * waypoints[i], &u, &v)) continue;
      io::drawCircle(img, u, v, 5, {255, 255, 255}, false);
      io::drawCircle(img, u, v, 2, magenta);
      io::drawLabel(img, int(u) + 6, int(v) - 12, std::to_string(i + 1), {255, 255, 255}, {120, 0, 120}, 1, 0.8, 1);
    }
    for (const ContactCheck& k : checked) {
      double u, v;
      if (!project(c, T_cam_model * k.point, &u, &v)) continue;
      const io::Rgb col = k.status == "ok" ? io::Rgb{40, 220, 40} : io::Rgb{200, 60, 60};
      io::drawCircle(img, u, v, 2.5, col);
    }
    if (pushed) {
      double u, v;
      if (project(c, T_cam_model * pushed->point, &u, &v)) {
        io::drawCircle(img, u, v, 7, {255, 230, 0}, false);
        io::drawCircle(img, u, v, 8, {255, 230, 0}, false);
      }
    }
    io::drawLabel(img, 4, 4, f.dead_reckoned ? banner + "  [pose from odometry: registration lost]" : banner,
                  {255, 255, 255}, {0, 0, 0}, 1);
    return withLegend(img, banner);
  }

  // The view for the remote supervisor (issue 8, item 6a): the camera view over a strip with the progress,
  // what was designated, and a legend of the colours.
  RgbImage withLegend(const RgbImage& view, const std::string& banner) const {
    const int line = io::textHeight(1) + 6, strip = 3 * line + 6;
    RgbImage out(view.width, view.height + strip, 3, 24);
    for (int v = 0; v < view.height; ++v)
      for (int u = 0; u < view.width; ++u) io::setPixel(out, u, v, io::getPixel(view, u, v));
    int y = view.height + 4;
    io::drawText(out, 6, y, banner, {255, 255, 255});
    y += line;
    std::string d = "designated by the supervisor: ";
    d += designated.empty() && no_go.empty() ? "nothing"
                                              : std::to_string(designated.size()) + " walled-in tube segment(s), " +
                                                    std::to_string(no_go.size()) + " no-go region(s), " +
                                                    std::to_string(waypoints.size()) + " way-points";
    io::drawText(out, 6, y, d, {255, 160, 255});
    y += line;
    std::vector<std::pair<io::Rgb, const char*>> keys = {{{230, 40, 40}, "demolished"},   {{40, 200, 60}, "obstacle points"},
                                                         {{20, 120, 255}, "fitted tubes"}, {{255, 0, 255}, "designated"},
                                                         {{40, 220, 40}, "contact ok"},   {{200, 60, 60}, "rejected"},
                                                         {{255, 230, 0}, "push"}};
    if (!unexplained.empty()) keys.push_back({{255, 140, 0}, "unexplained"});
    int x = 6;
    for (const auto& [col, name] : keys) {
      io::fillRect(out, x, y + 1, 9, 9, col);
      io::drawText(out, x + 13, y + 1, name, {220, 220, 220});
      x += 13 + io::textWidth(name) + 12;
    }
    return out;
  }

  std::string bannerText(int step, double progress) const {
    char buf[160];
    std::snprintf(buf, sizeof buf, "step %d  progress %.1f %%", step, 100 * progress);
    std::string s = buf;
    if (truth) {
      std::snprintf(buf, sizeof buf, " (true %.1f %%)", 100 * truth->trueProgress());
      s += buf;
    }
    return s;
  }

  // ---- measuring from farther back (wide_view_margin_px) ------------------------------------------------
  // What a push at `c` may take or make fall: its brick, whose joints the loop does not know (a unit either
  // side along the course), and the course above; clipped to the surveyed wall.
  // `column`: up to the top of the wall that stands over the contact instead (a brick that falls takes down
  // what it held, and the courses over it may rest on nothing else), as far as the wall map shows it standing.
  std::array<Eigen::Vector3d, 4> pushRegion(const ContactCheck& c, bool column = false) const {
    const double H = p.brick_size_m.y(), W = p.brick_size_m.x();
    const double h0 = std::max(0.0, std::floor(c.height_m / H) * H);
    double h1 = std::min(wall_top_m, h0 + 2 * H);
    while (column && h1 < wall_top_m - 1e-9 && intact(c.along_m, h1 + 0.5 * H)) h1 = std::min(wall_top_m, h1 + H);
    const double a0 = std::max(wall_left_m, c.along_m - W), a1 = std::min(wall_right_m, c.along_m + W);
    return {wf.point(a0, h0), wf.point(a1, h0), wf.point(a1, h1), wf.point(a0, h1)};
  }
  // A planar quadrilateral in front of a pinhole camera is inside its image when its corners are.
  bool inView(const Pose& T_model_cam, const CameraIntrinsics& c, const std::array<Eigen::Vector3d, 4>& q,
              double m) const {
    const Pose T_cam_model = T_model_cam.inverse();
    return std::all_of(q.begin(), q.end(), [&](const Eigen::Vector3d& x) {
      double u = 0, v = 0;
      return project(c, T_cam_model * x, &u, &v) && u >= m && u <= c.width - 1 - m && v >= m && v <= c.height - 1 - m;
    });
  }
  // The nearest standoff behind the working one (2 cm grid) from which the push's region is in view, up to
  // the survey's; nullopt when the working pose sees it (or the check is off).
  std::optional<double> wideStandoff(const ContactCheck& c, double along, double working, const CameraIntrinsics& cam) const {
    if (p.wide_view_margin_px < 0) return std::nullopt;
    const auto region = pushRegion(c);
    if (inView(last.T_model_cam, cam, region, p.wide_view_margin_px)) return std::nullopt;
    const double survey = wf.front(T_model_base_survey.translation());
    for (double d = working + 0.02; d < survey; d += 0.02) {
      if (inView(wf.basePose(along, d) * T_base_cam, cam, region, p.wide_view_margin_px)) return d;
    }
    return std::max(working, survey);  // the wall's whole view: the best there is
  }
  bool tilting() const { return p.tilt_view_margin_px >= 0 && robot.maxCameraTilt() > 0; }
  // The camera tilt from which a push's region is in view: nullopt when the view as it is sees it (or the
  // camera does not tilt); else the smallest on a 3 deg grid within the motor's range that does, or nullopt
  // when none does (the push is measured as it is).
  std::optional<double> tiltFor(const ContactCheck& c, const Pose& T_model_base, const CameraIntrinsics& cam) const {
    if (!tilting()) return std::nullopt;
    const double m = p.tilt_view_margin_px, max = robot.maxCameraTilt(), step = 3 * kDeg;
    // The whole column that may come down if one view holds it, else the brick and the course above.
    for (const bool column : {true, false}) {
      const auto region = pushRegion(c, column);
      if (inView(last.T_model_cam, cam, region, m)) return std::nullopt;
      for (int k = 0; k * step <= max + 1e-9; ++k) {
        for (const double t : {k * step, -k * step}) {
          if (inView(T_model_base * mountAt(t), cam, region, m)) return t;
        }
      }
    }
    return std::nullopt;
  }
  // Tilts the camera to where it sees `c`'s region and takes the snapshot there (the base does not move);
  // false when the view as it is already sees it, or no tilt does. The motor stops within a degree or two
  // of the command (commanded -3 deg, it read -1.0 on the 1.0 x 0.6 m wall's seed 3, and the bottom course
  // was measured 14-21 % short): if the view still misses the region, the command goes past by what the
  // reading missed, twice at most.
  bool lookTiltedAt(const ContactCheck& c, const Pose& T_model_base) {
    bool looked = false;
    for (int k = 0; k < 3; ++k) {
      const std::optional<double> tilt = tiltFor(c, T_model_base, last.snap.camera);
      if (!tilt) break;
      const double max = robot.maxCameraTilt();
      // Already commanded there (now or on an earlier contact) and the view misses it: the motor stopped short.
      const bool short_of_it = looked || std::abs(*tilt - tilt_cmd) < 1e-9;
      const double cmd = std::clamp(short_of_it ? tilt_cmd + (*tilt - last.snap.camera_tilt_rad) : *tilt, -max, max);
      if (std::abs(cmd - tilt_cmd) < 0.1 * kDeg) break;
      std::string ignored;
      tiltTo(cmd);
      perceive(last, false, &ignored);
      retakeIfNeeded(last, false, &ignored);
      looked = true;
    }
    return looked;
  }
  bool registered(const Frame& f) const { return !f.dead_reckoned && f.result.status == FrameStatus::Ok; }
  // `after` registered to `before` directly (odometry IA + ICP on the pair, no reference): late in the task
  // the survey's reference no longer overlaps enough, but two views from the same pose differ by one push.
  // Both cropped half a metre behind the wall, as the survey is, so that the room does not steer ICP.
  std::optional<Pose> pairPose(const Frame& before, const Frame& after) const {
    PropagatorParams pp = variantParams("odom-naive-nofeedback");
    pp.setSeed(p.seed);
    // The crop blanks what lies beyond it, and late in the task that is the room through the holes: blind
    // patches that are no occluder (a re-survey pair on the 1.0 x 0.6 m wall, seed 5: 23 % "blind", and the
    // loop ended lost). Occluders are the working frames' check (perceive), not this one's.
    pp.max_blind_fraction = 1.0;
    Propagator pair(pp);
    const double range =
        std::max(wf.front(before.T_model_cam.translation()), wf.front(after.T_model_cam.translation())) + 0.5;
    try {
      pair.process(cropped(before.snap.depth, range, before.snap.camera.depth_scale), before.snap.camera,
                   before.snap.odometry_camera, before.snap.time_s);
    } catch (const DataError&) {
      return std::nullopt;
    }
    const FrameResult r = pair.process(cropped(after.snap.depth, range, after.snap.camera.depth_scale), after.snap.camera,
                                       after.snap.odometry_camera, after.snap.time_s);
    if (r.status != FrameStatus::Ok) return std::nullopt;
    return r.pose;
  }
  // A pose found after perceive() observed the wall map with its first one: the frame is observed again
  // under a new stamp (the contact checks read only the latest stamp).
  void repose(Frame& f, const Pose& T_model_cam, bool dead_reckoned, bool observe) {
    setMovedPose(f, T_model_cam);
    f.T_model_base.reset();
    f.dead_reckoned = dead_reckoned;
    f.stamp = stamps++;
    if (observe && f.result.status != FrameStatus::Degraded && !f.odometry_fault)
      map.observe(wf, f.snap.depth, f.snap.camera, f.T_model_cam, p.wall_band_m, f.stamp);
  }
  // Back to the working pose from a wide view, registered to `anchor`, the view this working pose had when
  // the robot relocated to it (the same pose, the same wall but for the sub-task's pushes): its pose is then
  // that view's, not a new sample of the reference registration's error (with those, an upward-tilted tool
  // touched the course below on seed 2 of the 1.0 x 0.6 m wall), and returns do not chain (each registered
  // to the one before would add up their errors). Else registered to the reference, else it goes the way of
  // a relocation without registration (toward max_dead_reckoned), whose view is the anchor from then on.
  bool returnTo(const Frame& anchor, const Subtask& t, SubtaskLog& log, std::string* why) {
    const Pose target = wf.basePose(0.5 * (t.a0 + t.a1), t.standoff);
    for (int it = 0; it < p.max_relocate_iterations; ++it) {
      const Eigen::Vector3d inc = increment(baseEstimate(last), target);
      if (it > 0 && std::hypot(inc.x(), inc.y()) < p.relocate_tol_m && std::abs(inc.z()) < p.relocate_tol_deg * kDeg) break;
      move(inc);
      perceive(last, true, why);
      log.retakes += retakeIfNeeded(last, true, why);
      const std::optional<Pose> T = pairPose(anchor, last);
      if (const std::optional<Pose> Tc = T ? onTubes(last, anchor.T_model_cam * *T, "return from a wide view", false) : T) {
        repose(last, *Tc, anchor.dead_reckoned, true);
        continue;
      }
      if (registered(last)) continue;
      if (!relocate(t, log, why)) return false;
      subtask_anchor = last;
      return true;
    }
    return true;
  }
  // returnTo the sub-task's working pose; false with the report's status "lost" and why.
  bool backToWork(const Subtask& t, const SubtaskLog& slog, DemolitionReport& rep) {
    std::string why;
    SubtaskLog scratch = slog;  // the returns are not the sub-task's relocation
    if (returnTo(*subtask_anchor, t, scratch, &why)) return true;
    rep.status = "lost";
    rep.message = "tracking lost returning to sub-task " + std::to_string(slog.index) + " after a wide view: " + why;
    return false;
  }
  // Every base move after the approach: the odometry check in perceive compares against what was commanded.
  void move(const Eigen::Vector3d& inc) {
    // The base moves with the camera level: relocations register (and dead-reckon) from the mount at tilt 0.
    tiltTo(0.0);
    robot.moveBase(inc.x(), inc.y(), inc.z());
    Pose m = Pose::Identity();
    m.translation() = Eigen::Vector3d(inc.x(), 0.0, inc.y());
    m.linear() = Eigen::AngleAxisd(inc.z(), Eigen::Vector3d::UnitY()).toRotationMatrix();
    commanded = commanded * m;
  }
  void tiltTo(double tilt_rad) {
    if (tilt_rad == tilt_cmd) return;
    robot.tiltCamera(tilt_rad);
    tilt_cmd = tilt_rad;
    tilt_moved = true;
  }
  // Drives to (along, standoff) and takes a snapshot there (one move: it only has to see).
  void lookFrom(double along, double standoff, std::string* why) {
    const Eigen::Vector3d inc = increment(baseEstimate(last), wf.basePose(along, standoff));
    move(inc);
    perceive(last, true, why, false);
    retakeIfNeeded(last, true, why, false);
  }

  // ---- the loop ----------------------------------------------------------------------------------------
  // A dead-reckoned frame's pose put where its own view of the face (a RANSAC plane of that frame alone)
  // says, against the survey's plane: turned about the floor's vertical through the camera and moved along
  // the wall's normal; the floor holds its height and tilt. Nothing (with why in `what`) when the view has
  // no face, or the correction is beyond the odometry's (resurvey_face_max_m, resurvey_face_max_deg).
  std::optional<Pose> onFace(const Frame& f, std::string* what) const {
    PropagatorParams pp = makeParams(p);
    pp.setSeed(p.seed + 7);
    Propagator single(pp);
    FrameResult r;
    try {
      r = single.process(cropped(f.snap.depth, wf.front(f.T_model_cam.translation()) + 0.5, f.snap.camera.depth_scale),
                         f.snap.camera);
    } catch (const DataError& e) {
      *what = std::string("no face plane: ") + e.what();
      return std::nullopt;
    }
    const Plane seen = r.plane.transformed(f.T_model_cam);
    const Eigen::Vector3d up = T_model_base_survey.linear() * Eigen::Vector3d(0, -1, 0);
    const auto flat = [&](Eigen::Vector3d v) {
      v -= v.dot(up) * up;
      return Eigen::Vector3d(v.normalized());
    };
    const Eigen::Vector3d ns = seen.normal().dot(wf.n) < 0 ? Eigen::Vector3d(-seen.normal()) : seen.normal();
    const Eigen::Vector3d hs = flat(ns), h0 = flat(wf.n);
    const double yaw = std::atan2(up.dot(hs.cross(h0)), hs.dot(h0));
    const Eigen::Vector3d c = f.T_model_cam.translation();
    // The face seen farther than the survey's plane says: the camera stands farther out.
    const double shift = std::abs(seen.signedDistance(c)) - wf.front(c);
    char buf[140];
    std::snprintf(buf, sizeof buf, "its view of the face moved it %.1f mm along the normal and turned it %.2f deg",
                  1e3 * shift, yaw / kDeg);
    *what = buf;
    if (!(std::abs(shift) <= p.resurvey_face_max_m && std::abs(yaw) <= p.resurvey_face_max_deg * kDeg)) return std::nullopt;
    Pose C = Pose::Identity();
    C.linear() = Eigen::AngleAxisd(yaw, up).toRotationMatrix();
    C.translation() = c - C.linear() * c;
    Pose T = Pose::Identity();
    T.translation() = shift * wf.n;
    return T * C * f.T_model_cam;
  }

  // `retakes` counts the degraded views it looked at again (the sub-task's log that needed it).
  bool resurvey(std::string* why, int* retakes, bool* chained) {
    if (resurveys >= p.max_resurveys) return false;
    ++resurveys;
    for (int it = 0; it < 2; ++it) {
      const Eigen::Vector3d inc = increment(baseEstimate(last), T_model_base_survey);
      move(inc);
      perceive(last, true, why);
      // The re-survey's last frame becomes the reference for every later one: never a degraded one.
      *retakes += retakeIfNeeded(last, true, why);
    }
    // Late in the task the reference no longer holds enough of what stands (mock-up seed 10: 17 % inliers
    // with 63 % of the wall gone): register the re-survey to the last frame that did register instead. That
    // view saw the wall as it stands but for the pushes since, and its pose is the reference's, so one link
    // of chaining, not a drift.
    // That frame is a working view, most of the re-survey's wide view lies outside it, and the pair's overlap
    // gate counts the re-survey's samples (1.0 x 0.6 m wall, seed 8: 9 % against 25 %): if the pair does not
    // register that way round, the working view is registered to the re-survey instead, and inverted.
    if (last.dead_reckoned && !last.odometry_fault && last_registered && last.result.status != FrameStatus::Degraded) {
      std::optional<Pose> T = pairPose(*last_registered, last);
      if (!T) {
        if (const std::optional<Pose> back = pairPose(last, *last_registered)) T = back->inverse();
      }
      const std::optional<Pose> Tc = T ? onTubes(last, last_registered->T_model_cam * *T, "re-survey chain", true) : T;
      if (Tc) {
        repose(last, *Tc, false, true);
        *chained = true;
      }
    }
    if (last.result.status == FrameStatus::Degraded) {
      *why = "re-survey " + std::to_string(resurveys) + " stayed degraded: " + last.result.message;
      return false;
    }
    // Neither: the re-survey's view holds every tube the survey fitted and the face that stands. Put on the
    // face (its standoff and heading), then checked and re-localised along the wall on the tubes, the pose is
    // measured in every direction but by ICP: the floor holds its height and tilt, the face its standoff and
    // heading, the tubes its place along the wall.
    if (last.dead_reckoned && !last.odometry_fault) {
      std::string face;
      const std::optional<Pose> Tf = onFace(last, &face);
      const std::optional<Pose> Tt = Tf ? onTubes(last, *Tf, "re-survey on the face", false) : Tf;
      if (Tt && along_checked) {
        repose(last, *Tt, false, true);
        if (report) {
          report->tube_events.push_back("snapshot " + std::to_string(last.stamp) + ", re-survey " + std::to_string(resurveys) +
                                        ": registered neither to the reference nor by chain; placed on the face (" + face +
                                        ") and the tubes instead");
        }
      } else {
        // A face pose the tubes did not confirm: none across the wall in view, or they contradict it.
        *why += "; on the face and the tubes: " + std::string(Tf ? "no tube across the wall confirms it; " : "") + face;
      }
    }
    if (last.dead_reckoned) {
      *why = "re-survey " + std::to_string(resurveys) + " did not register either: " + *why;
      return false;
    }
    const Pose T_model_new = last.T_model_cam;
    prop.reset();
    const DepthImage ref = cropped(last.snap.depth, wf.front(T_model_new.translation()) + 0.5, last.snap.camera.depth_scale);
    try {
      last.result = prop.process(ref, last.snap.camera, last.snap.odometry_camera, last.snap.time_s);
      startFrom(ref, last.snap);
    } catch (const DataError& e) {
      *why = std::string("re-survey: no wall plane to restart from: ") + e.what();
      return false;
    }
    T_model_ref = T_model_new;
    return true;
  }

  bool relocate(const Subtask& t, SubtaskLog& log, std::string* why) {
    const double staging = *std::min_element(p.standoffs_m.begin(), p.standoffs_m.end());
    if (t.standoff < staging - 1e-9) return closeIn(t, staging, log, why);
    const Pose target = wf.basePose(0.5 * (t.a0 + t.a1), t.standoff);
    for (int it = 0; it < p.max_relocate_iterations; ++it) {
      const Eigen::Vector3d inc = increment(baseEstimate(last), target);
      log.reached_error_m = std::hypot(inc.x(), inc.y());
      log.reached_error_deg = std::abs(inc.z()) / kDeg;
      if (it > 0 && log.reached_error_m < p.relocate_tol_m && log.reached_error_deg < p.relocate_tol_deg) break;
      move(inc);
      perceive(last, true, why);
      // Each step's pose steers the next move, so a degraded one is looked at again before it is used.
      log.retakes += retakeIfNeeded(last, true, why);
      if (last.odometry_fault) break;  // no pose to steer by: re-survey (below)
    }
    // Still degraded after the retakes: its pose is the best estimate, but not one to push from; it counts
    // like a relocation without registration.
    if (last.result.status == FrameStatus::Degraded) {
      *why = "degraded after " + std::to_string(p.max_degraded_retakes) + " retakes: " + last.result.message;
      last.dead_reckoned = true;
    }
    // A relocation that ends without registration leans on odometry; a few in a row are bounded drift, more
    // are not.
    dead_reckoned_in_a_row = last.dead_reckoned ? dead_reckoned_in_a_row + 1 : 0;
    log.dead_reckoned = last.dead_reckoned;
    log.off_floor_m = last.off_floor_m;
    log.off_floor_deg = last.off_floor_deg;
    log.odometry_faults += last.odometry_fault ? 1 : 0;
    if (dead_reckoned_in_a_row > p.max_dead_reckoned || last.odometry_fault) {
      // Re-survey: back to the survey pose, whose view still holds the floor, the tubes and every brick left
      // standing; if that registers, it becomes the new reference, and the relocation is tried again.
      if (!resurvey(why, &log.retakes, &log.resurvey_chained)) return false;
      dead_reckoned_in_a_row = 0;
      return relocate(t, log, why);
    }
    logTruth(t, log);
    return true;
  }
  // The wall frame's true counterpart: the true base relative to the true wall.
  void logTruth(const Subtask& t, SubtaskLog& log) const {
    if (!truth) return;
    const Plane tp = truth->trueWallPlane().transformed(truth->trueBase().inverse());
    log.true_error_m = std::abs(tp.signedDistance(Eigen::Vector3d::Zero()) - t.standoff);
    log.true_error_deg = std::abs(std::atan2(-tp.normal().x(), -tp.normal().z())) / kDeg;
    const Pose err = truth->trueBase().inverse() * T_world_model_truth * baseEstimate(last);
    log.true_along_error_m = std::abs(err.translation().x());
  }
  // A close standoff (DemolitionParams::close_standoffs_m): relocate to the nearest of the others, then
  // drive the last few centimetres straight in on odometry. From 0.62 m the camera is 0.52 m from the wall
  // and late in the task sees mostly holes: registration there was lost on 2 of 6 seeds of the 1.0 x 0.6 m
  // wall and once accepted a pose 46 mm off along the normal, where 4 cm of wheel odometry drift by about
  // a millimetre.
  bool closeIn(const Subtask& t, double staging, SubtaskLog& log, std::string* why) {
    Subtask at = t;
    at.standoff = staging;
    if (!relocate(at, log, why)) return false;
    const Pose target = wf.basePose(0.5 * (t.a0 + t.a1), t.standoff);
    move(increment(baseEstimate(last), target));
    perceive(last, true, why, true, true);
    log.retakes += retakeIfNeeded(last, true, why, true, true);
    if (last.odometry_fault) {
      ++log.odometry_faults;
      if (!resurvey(why, &log.retakes, &log.resurvey_chained)) return false;
      return relocate(t, log, why);
    }
    const Eigen::Vector3d inc = increment(baseEstimate(last), target);
    log.reached_error_m = std::hypot(inc.x(), inc.y());
    log.reached_error_deg = std::abs(inc.z()) / kDeg;
    logTruth(t, log);
    return true;
  }

  // Fills `rep` as it goes, so that a robot failing mid-run (an Error from the RobotInterface) leaves the
  // steps done so far in the report.
  DemolitionReport run(DemolitionReport& rep) {
    report = &rep;
    if (!approach(rep)) return rep;
    try {
      survey(rep);
    } catch (const DataError& e) {
      rep.status = "approach_failed";
      rep.message = std::string("survey: ") + e.what();
      return rep;
    }
    if (on_survey) on_survey(last.snap);  // the designation episode (issue 8), before anything is planned
    rep.designation_rejected = validateDesignated();
    if (!rep.designation_rejected.empty()) {
      // A constraint the robot cannot place on the wall is neither used nor dropped: the supervisor designates
      // again before anything is pushed.
      rep.status = "designation_rejected";
      rep.message = rep.designation_rejected.front();
      if (rep.designation_rejected.size() > 1) rep.message += " (and " + std::to_string(rep.designation_rejected.size() - 1) + " more)";
      return finish(rep);
    }
    const int columns = int(std::ceil((wall_right_m - wall_left_m) / p.brick_size_m.x()));
    const int max_pushes = p.max_pushes > 0 ? p.max_pushes : 3 * columns * int(rowHeights().size());
    const change::ChangeDetector detector;
    int step = 0;
    const double brick_face = p.brick_size_m.x() * p.brick_size_m.y();
    std::string stop_note;
    for (int pass = 0;; ++pass) {
      pass_rejections.clear();
      const std::vector<Subtask> tasks = plan(wf.along(baseEstimate(last).translation()));
      int pushed_this_pass = 0;
      // A sub-task worked from a pose with an error bound: dead-reckoned, or closed in on odometry.
      bool uncertain_this_pass = false;
      for (const Subtask& t : tasks) {
        SubtaskLog slog;
        slog.index = int(rep.subtasks.size());
        slog.along_min_m = t.a0;
        slog.along_max_m = t.a1;
        slog.standoff_m = t.standoff;
        slog.contacts = int(t.contacts.size());
        slog.base_target = Eigen::Vector3d(0.5 * (t.a0 + t.a1), t.standoff, 0.0);
        std::string why;
        if (!relocate(t, slog, &why)) {
          rep.subtasks.push_back(slog);
          rep.status = "lost";
          rep.message = "tracking lost after relocating to sub-task " + std::to_string(slog.index) + ": " + why;
          return finish(rep);
        }
        rep.subtasks.push_back(slog);
        subtask_anchor = last;
        uncertain_this_pass = uncertain_this_pass || pose_margin_m > 0;
        for (std::size_t next = 0; next < t.contacts.size();) {
          if (step >= max_pushes) {
            rep.status = "max_pushes";
            rep.message = "stopped after " + std::to_string(step) + " pushes";
            return finish(rep);
          }
          const double cpu0 = threadCpuMs();
          const Pose T_model_base = baseEstimate(last);
          const robot::CollisionChecker checker = this->checker(T_model_base);
          const planning::ArmPlanner planner(checker, plannerParams());
          // The next valid contact, each checked against the latest snapshot before use.
          std::vector<ContactCheck> checked;
          std::optional<planning::ArmQuery> query;
          ContactCheck chosen;
          for (; next < t.contacts.size() && !query; ++next) {
            ContactCheck c = t.contacts[next];
            query = check(c, planner, T_model_base);
            // A contact the view as it is does not see, with a camera that tilts: look at it (the base and
            // the arm's pose stay), and check it on that view.
            if (!query && c.status == "unobserved") {
              if (lookTiltedAt(c, T_model_base)) {
                c = t.contacts[next];
                query = check(c, planner, T_model_base);
              }
            }
            if (!query) ++pass_rejections[c.status];
            checked.push_back(c);
            if (query) chosen = c;
          }
          if (!query) break;
          double cpu_check = threadCpuMs() - cpu0;
          // Out of the view, with a camera that tilts: tilt it to where it sees the push's region (the base
          // stays, and so does the arm's pose), and check the contact again on that view.
          bool looked = lookTiltedAt(chosen, T_model_base);
          // Out of the working view, else: the before snapshot from farther back (the last wide one if no
          // push since and it sees the region), then back to work, where the contact is checked again.
          const double along = 0.5 * (t.a0 + t.a1);
          const std::optional<double> wide =
              tilting() ? std::nullopt : wideStandoff(chosen, along, t.standoff, last.snap.camera);
          std::optional<Frame> wide_before;
          Pose T_model_base_now = T_model_base;
          std::optional<robot::CollisionChecker> checker_now;
          std::optional<planning::ArmPlanner> planner_now;
          if (wide && wide_frame &&
              inView(wide_frame->T_model_cam, wide_frame->snap.camera, pushRegion(chosen), p.wide_view_margin_px)) {
            wide_before = *wide_frame;  // seen from there after the last push: no need to go back
          } else if (wide) {
            std::string ignored;
            lookFrom(along, *wide, &ignored);
            wide_before = wide_frame = last;
            if (!backToWork(t, slog, rep)) return finish(rep);
            looked = true;
          }
          if (looked) {
            const double cpu2 = threadCpuMs();
            T_model_base_now = baseEstimate(last);
            checker_now.emplace(this->checker(T_model_base_now));
            planner_now.emplace(*checker_now, plannerParams());
            ContactCheck again = t.contacts[next - 1];
            query = check(again, *planner_now, T_model_base_now);
            cpu_check += threadCpuMs() - cpu2;
            if (!query) {
              ++pass_rejections[again.status];
              continue;  // from where it now stands the contact is not valid: the next one
            }
            chosen = again;
          }
          const planning::ArmPlanner& use = planner_now ? *planner_now : planner;
          StepLog s;
          s.step = step;
          s.subtask = slog.index;
          s.base_estimate = T_model_base_now;
          if (truth) s.base_true = truth->trueBase();
          s.contact = chosen;
          s.camera_tilt_deg = last.snap.camera_tilt_rad / kDeg;
          s.contacts_checked = int(checked.size());
          s.contacts_rejected = int(checked.size()) - 1;
          const planning::ArmPlan plan = use.plan(*query);
          s.plan_status = planning::statusName(plan.status);
          s.plan_ms = plan.total_cpu_ms;
          if (!plan.ok()) {
            plan_failed.emplace_back(chosen.along_m, chosen.height_m);
            ++pass_rejections["no_path"];
            rep.steps.push_back(s);  // logged, not a push: the arm did not move
            continue;  // a clean skip: the contact stays unvisited, nothing moved
          }
          const ArmExecution ex = robot.executeArm(plan.path, plan.approach);
          s.collision = ex.collision;
          s.collision_what = ex.what;
          if (ex.collision) ++rep.collisions;
          // Verify: snapshot, propagate, diff against the snapshot the contact was chosen on (or the wide one).
          Frame before = last;
          std::string lost;
          wide_frame.reset();  // the wall has changed
          perceive(last, false, &lost);
          // A degraded verification snapshot (someone stepped in, the camera shook from the push) would put
          // its occluder or blur into the diff, and a dropped frame its holes: look again from the same pose.
          s.retakes = retakeIfNeeded(last, false, &lost);
          std::optional<Frame> work_after;  // set when the robot went to look from farther back
          bool measure_at_work = false;
          if (wide_before && !torn(last)) {
            // The after view from where the wide before was taken.
            work_after = last;
            const Eigen::Vector3d b = baseEstimate(*wide_before).translation();
            lookFrom(wf.along(b), wf.front(b), &lost);
            // The pair registered to itself (two views from one pose, one push apart), the after's pose
            // through the before's (odometry's, when that is dead-reckoned: the diff then re-fits its plane,
            // below); else both registered to the reference; else the working pose's pair measures.
            const std::optional<Pose> T_pair = pairPose(*wide_before, last);
            const std::optional<Pose> T_view = T_pair ? onTubes(last, wide_before->T_model_cam * *T_pair, "wide view", false) : T_pair;
            if (T_view) {
              repose(last, *T_view, wide_before->dead_reckoned, false);
              s.pair_registered = true;
            }
            wide_frame = last;
            if ((registered(last) && registered(*wide_before)) || T_view) {
              before = *wide_before;
              s.measured_standoff_m = wf.front(baseEstimate(last).translation());
            } else {
              measure_at_work = true;
            }
          }
          // What the diff compares `before` with: the robot may stand at the wide pose (`last`) while a
          // failed wide pair leaves the working pose's pair to measure.
          const Frame& after = measure_at_work ? *work_after : last;
          // Still without readings: the sensor has failed, not the tracking. Say so and stop.
          if (torn(after)) {
            rep.status = "lost";
            rep.message = "no usable snapshot after push " + std::to_string(step) + " in " +
                          std::to_string(s.retakes + 1) + " tries: " + std::to_string(after.readings) +
                          " depth readings, against " + std::to_string(good_readings) + " in the last one used";
            rep.steps.push_back(s);
            return finish(rep);
          }
          const double cpu1 = threadCpuMs();
          const Pose T_cam_model = before.T_model_cam.inverse();  // before's camera
          const Pose T_before_after = T_cam_model * after.T_model_cam;
          change::Scan scan_before = scanOf(before.snap.depth, before.snap.camera, Pose::Identity());
          Plane wall_before = plane0.transformed(T_cam_model);
          // A dead-reckoned pose is off by millimetres along the wall's normal (5-6 mm on the mock-up's
          // wall end), and the diff judges every reading against this plane: pushes there measured 7-13 %
          // short. The face around the push is intact and planar, so the plane is re-fitted to it. A
          // registered pose's plane is kept unless the face departs from it where the push is measured.
          if (const auto refit = refitFacePlane(scan_before.points, wall_before)) {
            double off = 0;
            for (const Eigen::Vector3d& q : pushRegion(chosen)) {
              const Eigen::Vector3d at = T_cam_model * q;
              off = std::max(off, std::abs(refit->signedDistance(at) - wall_before.signedDistance(at)));
            }
            if (before.dead_reckoned || off > p.face_refit_threshold_m) {
              s.plane_refit = true;
              s.plane_refit_angle_deg = planeAngle(*refit, wall_before) * 180.0 / M_PI;
              const Eigen::Vector3d at = T_cam_model * chosen.point;  // the contact, before camera
              s.plane_refit_offset_mm = 1e3 * (refit->signedDistance(at) - wall_before.signedDistance(at));
              wall_before = *refit;
            }
          }
          // The courses in before's camera frame: a tube over a course hides part of its bricks from every
          // pose at the camera's height, and the diff completes them from what it sees (docs/change.md).
          const Eigen::Vector3d up_cam = T_cam_model.linear() * wf.u;
          const change::Courses courses{up_cam, up_cam.dot(T_cam_model * wf.o), p.brick_size_m.y()};
          const change::DiffResult diff = detector.run(
              scan_before, scanOf(after.snap.depth, after.snap.camera, T_before_after), wall_before, courses);
          const change::StepProgress sp = tracker->addStep(diff, before.T_model_cam);
          s.measured_area_m2 = diff.area_m2;
          s.occlusion_fill_m2 = diff.occlusion_fill_m2;
          if (diff.area_m2 < p.failed_push_fraction * brick_face) failed.emplace_back(chosen.along_m, chosen.height_m);
          s.progress = rep.wall_area_m2 > 0 ? sp.cumulative_area_m2 / rep.wall_area_m2 : 0.0;
          s.frame_status = toString(after.result.status);
          if (after.result.status != FrameStatus::Ok) s.frame_message = after.result.message;
          s.dead_reckoned = after.dead_reckoned;
          s.perception_ms = cpu_check + (threadCpuMs() - cpu1) + after.result.time_ms;
          if (truth) {
            s.truth = truth->lastPush();
            s.true_progress = truth->trueProgress();
          }
          if (views) {
            s.view = view(after, checked, &chosen, bannerText(step, s.progress));
            s.scene = scene(after, &chosen);
          }
          rep.progress = s.progress;
          ++step;
          ++pushed_this_pass;
          if (callback) callback(s);
          s.view = RgbImage();
          s.scene = SceneSnapshot();  // a run keeps its clouds on disk, not in the report
          rep.steps.push_back(std::move(s));
          // Back to work for the next contact (wide_frame stays the next push's before, if it sees there).
          if (work_after && next < t.contacts.size() && !backToWork(t, slog, rep)) return finish(rep);
        }
      }
      if (pushed_this_pass == 0 && uncertain_this_pass) {
        // Nothing pushed, but some of it was judged from a pose with an error bound, which keeps the
        // tool off everything near a tube: that is no proof that nothing is left (mock-up seed 13: a side of
        // the wall worked from two dead-reckoned poses rejected 26 of 27 contacts, and the run ended done
        // with 14 bricks there standing). A re-survey gives a registered pose; then one more pass.
        std::string why;
        int retakes = 0;
        bool chained = false;
        if (resurvey(&why, &retakes, &chained)) {
          dead_reckoned_in_a_row = 0;
          continue;
        }
        if (!why.empty()) stop_note = " (the last pass was judged from poses with an error bound; " + why + ")";
      }
      if (pushed_this_pass == 0) break;
    }
    rep.status = "done";
    rep.message = "no valid contact point left";
    rep.last_pass_rejections = pass_rejections;
    if (!pass_rejections.empty()) {
      // Most frequent reason first: the one a supervisor acts on.
      std::vector<std::pair<std::string, int>> by(pass_rejections.begin(), pass_rejections.end());
      std::stable_sort(by.begin(), by.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
      int total = 0;
      for (const auto& b : by) total += b.second;
      rep.message += " (" + std::to_string(total) + " candidates in the last pass:";
      for (std::size_t i = 0; i < by.size(); ++i) rep.message += (i ? ", " : " ") + std::to_string(by[i].second) + " " + by[i].first;
      rep.message += ")";
    }
    rep.message += stop_note;
    return finish(rep);
  }

  // Back to the survey pose for a last look at the whole wall.
  DemolitionReport& finish(DemolitionReport& rep) {
    if (truth) rep.true_progress = truth->trueProgress();
    rep.designated = designatedNow();
    const Pose target = T_model_base_survey;  // the survey pose, model frame
    std::string why;
    for (int it = 0; it < 2; ++it) {
      const Eigen::Vector3d inc = increment(baseEstimate(last), target);
      move(inc);
      perceive(last, true, &why);
    }
    rep.final_view = view(last, {}, nullptr, bannerText(int(rep.steps.size()), rep.progress));
    rep.final_scene = scene(last, nullptr);
    return rep;
  }
};

std::vector<robot::JointVector> armRoundTrip(const std::vector<robot::JointVector>& path,
                                             const std::vector<robot::JointVector>& approach) {
  std::vector<robot::JointVector> way(path);
  if (path.empty()) return way;
  way.insert(way.end(), approach.begin(), approach.end());
  for (std::size_t i = approach.size(); i-- > 0;) way.push_back(i > 0 ? approach[i - 1] : path.back());
  for (std::size_t i = path.size() - 1; i-- > 0;) way.push_back(path[i]);
  return way;
}

DemolitionLoop::DemolitionLoop(RobotInterface& robot, DemolitionParams params, const GroundTruth* truth)
    : impl_(std::make_unique<Impl>(robot, std::move(params), truth)) {}
DemolitionLoop::~DemolitionLoop() = default;

void DemolitionLoop::onStep(std::function<void(const StepLog&)> callback, bool views) {
  impl_->callback = std::move(callback);
  impl_->views = views;
}

void DemolitionLoop::addDesignatedObstacles(const std::vector<robot::Capsule>& capsules) {
  impl_->designated.insert(impl_->designated.end(), capsules.begin(), capsules.end());
  impl_->zones_valid = false;
}

void DemolitionLoop::addDesignated(const Designated& d) {
  addDesignatedObstacles(d.tubes);
  impl_->no_go.insert(impl_->no_go.end(), d.no_go.begin(), d.no_go.end());
  impl_->waypoints.insert(impl_->waypoints.end(), d.waypoints.begin(), d.waypoints.end());
  impl_->rejected_input.insert(impl_->rejected_input.end(), d.rejected.begin(), d.rejected.end());
}

void DemolitionLoop::onSurvey(std::function<void(const Snapshot&)> callback) { impl_->on_survey = std::move(callback); }

DemolitionReport DemolitionLoop::run() {
  DemolitionReport rep;
  try {
    return impl_->run(rep);
  } catch (const Error& e) {
    rep.status = "error";
    rep.message = e.what();
    rep.device_error = dynamic_cast<const DeviceError*>(&e) != nullptr;
    if (impl_->truth) rep.true_progress = impl_->truth->trueProgress();
    return rep;
  }
}

}  // namespace demoseg::autonomy
