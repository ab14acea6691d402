#pragma once
// The paper's mock-up (Sect. 6.1, Fig. 8): a wooden brick wall of 90 bricks (7 x 4.5 x 3.5 cm, 10 per
// course, 9 courses) standing on the floor of a room, with cylindrical tubes fixed onto its front face.
// The robot pushes bricks out through the wall; the room shows through the holes.
#include <vector>

#include "demoseg/sim/scenario.hpp"

namespace demoseg::sim {

struct Brick {
  int id = 0, course = 0, index = 0;  ///< course 0 stands on the floor; index counts from the left (-x)
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();  ///< world box, metres
  bool fixed_by_tube = false;  ///< a tube is fixed in front of it: it is never pushed out
  int walled_in = -1;          ///< the walled-in tube behind its face (MockupParams::walled_in_tubes), -1 none
  int removed_at_frame = -1;   ///< first frame in which it is gone, -1 if never
  Colour albedo{196, 148, 96};
  Eigen::Vector3d centre() const { return 0.5 * (min + max); }
  /// Held in place (a tube's clamps or a walled-in tube): a push does not move it.
  bool held() const { return fixed_by_tube || walled_in >= 0; }
};

struct MockupParams {
  double brick_width_m = 0.07, brick_height_m = 0.045, brick_depth_m = 0.035;
  int bricks_per_course = 10, courses = 9;
  /// Odd courses are shifted by half a brick (running bond, as bricks are laid), so the wall is 73.5 cm wide
  /// and 40.5 cm high; the paper rounds to 70 x 42 cm.
  bool running_bond = true;
  double room_depth_m = 1.5;        ///< wall front face to the room's back wall
  double standoff_m = 0.85;         ///< camera to wall front face (Kinect minimum 0.5 m)
  double camera_height_m = 0.33;    ///< Kinect above the floor on the youBot
  double camera_forward_m = 0.10;   ///< Kinect ahead of the base centre
  double reach_m = 0.20;            ///< the arm reaches bricks whose centre is within this x of the base
  SweepPlan sweep;
  /// -1: the paper mock-up's four tubes at their fixed places (data/mockup30). N >= 0: N straight tubes laid
  /// out from the seed (vertical and horizontal in turn, radius 1-2 cm, kept 8 cm apart), for other walls.
  int tube_count = -1;
  /// Walled-in tubes (issue 8) hidden inside the bricks, laid out from the seed: no ray sees them, the bricks
  /// in front of one do not move, and pushing one is a collision (PushOutcome::walled_in). 0: none (the
  /// paper's mock-up; data/mockup30).
  int walled_in_tubes = 0;
  /// The wall `width_m` x `height_m` in bricks of `brick` (W, H, D): bricks per course and courses rounded to
  /// the nearest whole brick (at least 1). Throws ParameterError for sizes that are not positive.
  void setWall(double width_m, double height_m, const Eigen::Vector3d& brick);
  double wallWidth() const { return bricks_per_course * brick_width_m + (running_bond && courses > 1 ? 0.5 * brick_width_m : 0.0); }
  double wallHeight() const { return courses * brick_height_m; }
};

/// A walled-in tube: a polyline axis inside the bricks (world frame), radius, depth of the axis behind the
/// wall's front face, and the bricks in front of it (pushing one of them is a collision).
struct WalledInTube {
  int id = 0;
  std::vector<Eigen::Vector3d> axis;
  double radius_m = 0;
  double depth_m = 0;
  std::vector<int> bricks_in_front;
  std::vector<Cylinder> cylinders() const;  ///< one per segment
};

/// What one push of the robot's tool did to the wall (MockupScenario::push).
struct PushOutcome {
  std::vector<int> pushed;  ///< bricks the tool knocked out
  std::vector<int> fallen;  ///< bricks that fell because nothing was left under them
  std::vector<int> blocked; ///< bricks the tool hit that are held by a tube's clamps (they did not move)
  std::vector<int> walled_in; ///< of those, the bricks with a walled-in tube behind their face: a collision
  double removed_front_area_m2 = 0;  ///< front faces of pushed + fallen bricks
};

class MockupScenario : public Scenario {
 public:
  explicit MockupScenario(std::uint64_t seed, const MockupParams& params = {});
  std::string name() const override { return "mockup"; }
  const Scene& scene() const override { return scene_; }
  Plane truePlane() const override;
  std::vector<Cylinder> obstacles() const override;
  BasePose startPose() const override;
  RobotParams robotParams() const override;
  StepRecord advance(int frame, const BasePose& true_base, Rng& rng) override;
  double plannedMove(int frame, const BasePose& odometry_base, Rng& rng) override;
  std::string sceneJson(const SceneContext& context, const std::vector<StepRecord>& steps) const override;

  const std::vector<Brick>& bricks() const { return bricks_; }
  const std::vector<Tube>& tubes() const { return tubes_; }
  const std::vector<WalledInTube>& walledInTubes() const { return walled_in_; }
  const MockupParams& params() const { return params_; }
  /// Present, not fixed, within reach of `base`, and removable without leaving a brick above unsupported.
  bool removable(int id, const BasePose& base) const;

  /// The robot's tool pushes with its tip at `tip` (world, the deepest point of the push) and radius
  /// `tool_radius_m`: every present brick whose front face the tip disc overlaps (by more than 1 mm) and whose
  /// face the tip passed by at least `min_penetration_m` is knocked out, unless a tube holds it; then every
  /// brick left with nothing under it falls, course by course. Removed bricks get `frame` as removed_at_frame.
  /// `entry` (optional) is where the tool's axis crosses the front face: an oblique tool also enters every
  /// brick its section overlaps there.
  PushOutcome push(const Eigen::Vector3d& tip, double tool_radius_m, int frame, double min_penetration_m = 0.005,
                   const Eigen::Vector3d* entry = nullptr);
  /// Standing bricks the tool's section overlaps (by more than 1 mm) at `p` on the face plane.
  std::vector<int> bricksUnder(const Eigen::Vector3d& p, double tool_radius_m) const;
  /// The bricks still standing.
  std::vector<const Brick*> presentBricks() const;
  bool present(int id) const { return bricks_[id].removed_at_frame < 0; }

 private:
  bool supported(int id, int ignoring) const;
  bool adjacentToHole(int id) const;
  void rebuildScene();

  MockupParams params_;
  std::vector<Brick> bricks_;
  std::vector<Tube> tubes_;
  std::vector<WalledInTube> walled_in_;
  std::vector<Box> room_;
  Scene scene_;
};

/// Whether (x, y) on the wall's face is a good place for the supervisor to point at: inside the wall's
/// outline by 3.5 cm and 3 cm beyond every visible tube's surface.
bool designationTargetClear(const MockupScenario& wall, double x, double y);

/// `count` walled-in tubes drawn from `rng`: a horizontal run, a vertical run or an L, their corners clear
/// targets (designationTargetClear) within |x| <= x_half_m and -y_top_m <= y <= -0.035 m, corners of different
/// tubes 6 cm apart, the axis in the middle of the bricks. With `min_free_bricks` > 0 a layout must pass
/// behind that many bricks no visible tube holds (so that a robot could push one). Fewer tubes than asked
/// where no layout is found in 2000 draws.
std::vector<WalledInTube> layoutWalledInTubes(const MockupScenario& wall, int count, double x_half_m, double y_top_m,
                                              Rng& rng, int min_free_bricks = 0);

}  // namespace demoseg::sim
