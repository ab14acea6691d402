// The simulator as the robot (issue 7, item 2): pushes, falling bricks, collisions, base motion.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "demoseg/autonomy/demolition.hpp"
#include "demoseg/autonomy/sim_robot.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/sim/mockup.hpp"
#include "demoseg/sim/robot.hpp"

using namespace demoseg;

namespace {
const sim::Brick& brickAt(const sim::MockupScenario& m, int course, double x) {
  for (const sim::Brick& b : m.bricks()) {
    if (b.course == course && b.min.x() <= x && x < b.max.x()) return b;
  }
  FAIL("no brick at course " << course << ", x " << x);
  return m.bricks().front();
}
}  // namespace

TEST_CASE("a push at a brick's centre knocks out exactly that brick, a push at a joint both", "[autonomy][sim]") {
  sim::MockupParams p;
  p.tube_count = 0;  // no tube holds anything
  sim::MockupScenario m(1, p);
  const sim::Brick& top = brickAt(m, p.courses - 1, 0.0);
  const Eigen::Vector3d c = top.centre();
  // Not far enough in: nothing moves.
  auto out = m.push(Eigen::Vector3d(c.x(), c.y(), 0.002), 0.012, 1);
  CHECK(out.pushed.empty());
  out = m.push(Eigen::Vector3d(c.x(), c.y(), 0.02), 0.012, 1);
  REQUIRE(out.pushed.size() == 1);
  CHECK(out.pushed[0] == top.id);
  CHECK(out.fallen.empty());
  CHECK(out.removed_front_area_m2 == Approx(p.brick_width_m * p.brick_height_m));
  // On the joint between two bricks of the course below (the tool's disc covers both faces).
  const sim::Brick& left = brickAt(m, p.courses - 2, 0.0);
  out = m.push(Eigen::Vector3d(left.max.x(), left.centre().y(), 0.02), 0.012, 2);
  CHECK(out.pushed.size() == 2);
}

TEST_CASE("a brick left with nothing under it falls, a brick a tube holds does not move", "[autonomy][sim]") {
  sim::MockupParams p;
  p.tube_count = 0;
  sim::MockupScenario m(1, p);
  // Course 1 brick resting on two course-0 bricks (running bond): remove both supports.
  const sim::Brick& upper = brickAt(m, 1, 0.0);
  const sim::Brick& a = brickAt(m, 0, upper.min.x() + 0.005);
  const sim::Brick& b = brickAt(m, 0, upper.max.x() - 0.005);
  REQUIRE(a.id != b.id);
  auto out = m.push(Eigen::Vector3d(a.centre().x(), a.centre().y(), 0.02), 0.012, 1);
  CHECK(out.fallen.empty());  // still resting on b
  out = m.push(Eigen::Vector3d(b.centre().x(), b.centre().y(), 0.02), 0.012, 2);
  REQUIRE(!out.fallen.empty());
  CHECK(std::find(out.fallen.begin(), out.fallen.end(), upper.id) != out.fallen.end());
  // Every brick still standing rests on something.
  for (const sim::Brick* s : m.presentBricks()) {
    if (s->course == 0) continue;
    bool rests = s->fixed_by_tube;
    for (const sim::Brick* t : m.presentBricks()) {
      if (t->course == s->course - 1 && std::min(t->max.x(), s->max.x()) - std::max(t->min.x(), s->min.x()) > 1e-3) rests = true;
    }
    CHECK(rests);
  }
  // The paper's mock-up: its tubes hold bricks.
  sim::MockupScenario paper(1);
  const sim::Brick* held = nullptr;
  for (const sim::Brick& x : paper.bricks()) {
    if (x.fixed_by_tube) held = &x;
  }
  REQUIRE(held);
  out = paper.push(Eigen::Vector3d(held->centre().x(), held->centre().y(), 0.02), 0.012, 1);
  CHECK(out.pushed.empty());
  CHECK(out.blocked.size() >= 1);
  CHECK(paper.present(held->id));
}

TEST_CASE("wall size, brick size and tube count parameters", "[autonomy][sim]") {
  sim::MockupParams p;
  p.setWall(1.0, 0.6, Eigen::Vector3d(0.10, 0.05, 0.04));
  CHECK(p.bricks_per_course == 10);
  CHECK(p.courses == 12);
  p.tube_count = 3;
  sim::MockupScenario m(5, p);
  REQUIRE(m.tubes().size() == 3);
  for (const sim::Tube& t : m.tubes()) {
    CHECK(t.cylinder.radius >= 0.01);
    CHECK(t.cylinder.radius <= 0.02);
    // On the wall's face, within its extent.
    CHECK(std::abs(t.cylinder.point.z() + t.cylinder.radius) < 1e-9);
    CHECK(std::abs(t.cylinder.point.x()) < 0.5 * p.wallWidth());
    CHECK(-t.cylinder.point.y() < p.wallHeight());
  }
  CHECK_THROWS_AS(p.setWall(0, 0.6, Eigen::Vector3d(0.1, 0.05, 0.04)), ParameterError);
}

TEST_CASE("an omnidirectional move without noise does what was commanded, and odometry sees the scale error",
          "[autonomy][sim]") {
  sim::RobotParams rp;
  rp.slip_lateral_per_m = rp.yaw_slip_rad_per_sqrt_m = rp.odom_noise_per_m = rp.odom_yaw_walk_rad_per_sqrt_m = 0;
  rp.scale_error_min = rp.scale_error_max = 0.02;
  sim::Robot r(rp, sim::BasePose{0, -1, 0}, sim::Rng(3));
  r.move(0.1, 0.2, 0.3);
  CHECK(r.truth().x == Approx(0.1).margin(1e-12));
  CHECK(r.truth().z == Approx(-0.8).margin(1e-12));
  CHECK(r.truth().yaw == Approx(0.3).margin(1e-12));
  const double k = 1 + r.scaleError();
  CHECK(std::abs(r.scaleError()) == Approx(0.02));
  CHECK(r.odometry().x == Approx(0.1 * k));
  CHECK(r.odometry().z == Approx(-1 + 0.2 * k));
  CHECK(r.odometry().yaw == Approx(0.3 * k));
}

TEST_CASE("the simulated Kinect's tilt: its reading is where the motor stopped, its range is enforced", "[autonomy][sim]") {
  autonomy::SimRobotParams sp;
  sp.seed = 4;
  {
    autonomy::SimRobot fixed(sp);  // the default: a fixed mount
    CHECK(fixed.maxCameraTilt() == 0.0);
    CHECK(fixed.snapshot().camera_tilt_rad == 0.0);
    CHECK_THROWS_AS(fixed.tiltCamera(0.1), ParameterError);
  }
  sp.camera_tilt_max_deg = 27;
  autonomy::SimRobot robot(sp);
  const double deg = M_PI / 180.0, sigma_read = sp.camera_tilt_reading_deg * deg, sigma_stop = sp.camera_tilt_error_deg * deg;
  for (const double cmd : {10.0, -20.0, 27.0}) {
    robot.tiltCamera(cmd * deg);
    INFO("command " << cmd << " deg, stopped at " << robot.trueCameraTilt() / deg);
    // Where it stopped: the command within 5 sigma of the motor's error; what the snapshot reads: that within
    // 5 sigma of the accelerometer's noise, and its odometry pose turned by the reading.
    CHECK(std::abs(robot.trueCameraTilt() - cmd * deg) < 5 * sigma_stop);
    const autonomy::Snapshot s = robot.snapshot();
    CHECK(std::abs(s.camera_tilt_rad - robot.trueCameraTilt()) < 5 * sigma_read);
    const robot::YoubotParams& yp = robot.model().params();
    const Pose turned = robot.odometryBase() * yp.T_base_camera * robot::kinectTiltMotion(s.camera_tilt_rad, yp.kinect_tilt_pivot_m);
    CHECK((turned.matrix() - s.odometry_camera.matrix()).norm() < 1e-9);
  }
  const double stopped = robot.trueCameraTilt();
  robot.tiltCamera(27 * deg);  // the same command: the motor does not move
  CHECK(robot.trueCameraTilt() == stopped);
  CHECK_THROWS_AS(robot.tiltCamera(28 * deg), ParameterError);
  CHECK_THROWS_AS(robot.tiltCamera(std::nan("")), ParameterError);
  sp.camera_tilt_max_deg = 95;
  CHECK_THROWS_AS(autonomy::SimRobot(sp), ParameterError);
}

TEST_CASE("an arm path through a tube is a collision, the parked arm is free", "[autonomy][sim]") {
  autonomy::SimRobotParams sp;
  sp.seed = 2;
  autonomy::SimRobot robot(sp);
  // The park pose and back: no motion, no collision.
  auto ex = robot.executeArm({robot::parkPose(), robot::parkPose()}, {});
  CHECK_FALSE(ex.collision);
  // The lower arm horizontal forward, the upper arm and the tool straight down (planar angles 90, 180, 180
  // deg; docs/robot.md): the tool's tip ends 0.17 m below the floor.
  robot::JointVector down;
  const double d = 3.14159265358979323846 / 180.0;
  down << 170 * d, 155 * d, -56 * d, 102.5 * d, 167.5 * d;
  REQUIRE(robot.model().forward(down).tip().y() > 0.1);  // y is down: below the floor
  ex = robot.executeArm({robot::parkPose(), robot::candlePose(), down}, {});
  CHECK(ex.collision);
  CHECK_FALSE(ex.what.empty());
  CHECK(robot.collisions() == 1);
}

namespace {
// The loop's robot with the arm driven as demoseg_sim_youbot drives it for a ROS driver: out along the path,
// into the wall along the approach, back out and back along the path, each leg streamed in steps of at most
// `step` rad through SimRobot::moveArmToward. Everything else is the simulator's.
class StreamedArm : public autonomy::RobotInterface {
 public:
  StreamedArm(autonomy::SimRobot& sim, double step) : sim_(sim), step_(step) {}
  const robot::YoubotModel& model() const override { return sim_.model(); }
  autonomy::Snapshot snapshot() override { return sim_.snapshot(); }
  Pose odometryBase() const override { return sim_.odometryBase(); }
  void moveBase(double dx, double dz, double dyaw) override { sim_.moveBase(dx, dz, dyaw); }
  autonomy::ArmExecution executeArm(const std::vector<robot::JointVector>& path,
                                    const std::vector<robot::JointVector>& approach) override {
    autonomy::ArmExecution ex;
    for (const auto& q : autonomy::armRoundTrip(path, approach)) {
      while ((sim_.arm() - q).norm() > 0) {
        const auto s = sim_.moveArmToward(q, step_);
        if (s.collision) {
          ex.collision = true;
          ex.completed = false;
          ex.what = s.what;
          sim_.recoverToPark();
          return ex;
        }
      }
    }
    return ex;
  }

 private:
  autonomy::SimRobot& sim_;
  double step_;
};
}  // namespace

TEST_CASE("an arm streamed state by state (as a ROS driver moves it) pushes what executeArm pushes",
          "[autonomy][sim]") {
  // The same closed loop twice on a small wall, once with executeArm's whole-motion check and once with the
  // arm streamed through moveArmToward in 0.03 rad steps: the streamed stroke (contact from the bricks the tip
  // enters, the push at the deepest point, the retraction checked too) must give the same world.
  autonomy::SimRobotParams sp;
  sp.seed = 2;
  sp.wall.setWall(0.49, 0.315, Eigen::Vector3d(0.07, 0.045, 0.035));
  autonomy::DemolitionParams dp;
  dp.seed = 2;
  autonomy::SimRobot whole(sp), streamed_sim(sp);
  StreamedArm streamed(streamed_sim, 0.03);
  const auto run = [&](autonomy::RobotInterface& r, const autonomy::SimRobot& truth) {
    autonomy::DemolitionLoop loop(r, dp, &truth);
    loop.onStep({}, false);
    return loop.run();
  };
  const autonomy::DemolitionReport a = run(whole, whole), b = run(streamed, streamed_sim);
  INFO(a.status << " / " << b.status << ": " << b.message);
  CHECK(a.status == b.status);
  for (const auto& st : b.steps) {
    if (st.collision) {
      INFO("first streamed collision, step " << st.step << ": " << st.collision_what);
      CHECK_FALSE(st.collision);
      break;
    }
  }
  CHECK(streamed_sim.collisions() == whole.collisions());
  CHECK(streamed_sim.demolishedBricks() == whole.demolishedBricks());
  REQUIRE(streamed_sim.pushTips().size() == whole.pushTips().size());
  REQUIRE(!whole.pushTips().empty());
  for (std::size_t i = 0; i < whole.pushTips().size(); ++i) {
    // The deepest streamed state is the approach's last waypoint, exactly.
    CHECK((streamed_sim.pushTips()[i] - whole.pushTips()[i]).norm() < 1e-9);
  }
  CHECK(streamed_sim.trueProgress() == Approx(whole.trueProgress()).margin(1e-12));
}

TEST_CASE("a streamed arm that touches a tube stops there until it is put back at park", "[autonomy][sim]") {
  autonomy::SimRobotParams sp;
  sp.seed = 2;
  autonomy::SimRobot robot(sp);
  robot::JointVector down;
  const double d = 3.14159265358979323846 / 180.0;
  down << 170 * d, 155 * d, -56 * d, 102.5 * d, 167.5 * d;  // the tool's tip 0.17 m below the floor
  autonomy::SimRobot::ArmStep s;
  for (const auto& q : {robot::candlePose(), down}) {
    for (int i = 0; i < 1000 && !s.collision && (robot.arm() - q).norm() > 0; ++i) s = robot.moveArmToward(q, 0.05);
  }
  REQUIRE(s.collision);
  CHECK_FALSE(s.what.empty());
  CHECK(robot.armStopped());
  CHECK(robot.collisions() == 1);
  // Stopped where it touched: short of the floor pose, and it refuses to go on.
  const robot::JointVector at = robot.arm();
  CHECK((at - down).norm() > 0.01);
  robot.moveArmToward(down, 0.05);
  CHECK((robot.arm() - at).norm() == 0);
  robot.recoverToPark();
  CHECK_FALSE(robot.armStopped());
  CHECK((robot.arm() - robot::parkPose()).norm() == 0);
  CHECK_THROWS_AS(robot.moveArmToward(robot::JointVector::Constant(std::nan("")), 0.05), ParameterError);
}
