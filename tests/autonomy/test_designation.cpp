// The closed loop with a walled-in tube (issue 8, items 4-5): the supervisor designates it with the laser at
// the survey pose, demoseg::hri turns the dwells into a capsule chain (and a no-go polygon), and the loop keeps
// the tool off every brick they lie behind. Judged by the simulator's ground truth, against the same wall run
// without the designation (the loop cannot see the tube and pushes into it).
#include <catch2/catch.hpp>

#include <algorithm>
#include <functional>
#include <map>
#include <optional>

#include "demoseg/autonomy/demolition.hpp"
#include "demoseg/autonomy/designation.hpp"
#include "demoseg/autonomy/report.hpp"
#include "demoseg/autonomy/sim_robot.hpp"
#include "demoseg/sim/mockup.hpp"

using namespace demoseg;

namespace {
// The seed's wall has one walled-in tube behind bricks the loop would push (the contrast below shows it).
constexpr std::uint64_t kSeed = 1;

autonomy::SimRobotParams walledInWall() {
  autonomy::SimRobotParams sp;
  sp.seed = kSeed;
  sp.wall.walled_in_tubes = 1;
  return sp;
}

// Whether the tool's disc (radius r) at the push's tip, on the wall's face, overlaps the polygon (world x, y).
bool discTouchesPolygon(const Eigen::Vector3d& tip, double r, const std::vector<Eigen::Vector3d>& poly) {
  const Eigen::Vector2d q(tip.x(), tip.y());
  bool inside = false;
  double dmin = 1e9;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d a(poly[j].x(), poly[j].y()), b(poly[i].x(), poly[i].y());
    if ((b.y() > q.y()) != (a.y() > q.y()) && q.x() < (a.x() - b.x()) * (q.y() - b.y()) / (a.y() - b.y()) + b.x()) inside = !inside;
    const double t = std::clamp((q - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    dmin = std::min(dmin, (a + t * (b - a) - q).norm());
  }
  return inside || dmin < r;
}
}  // namespace

TEST_CASE("a brick with a walled-in tube behind it does not move, and pushing it is reported", "[autonomy][sim][designation]") {
  sim::MockupParams p;
  p.walled_in_tubes = 1;
  sim::MockupScenario m(kSeed, p);
  REQUIRE(m.walledInTubes().size() == 1);
  const sim::WalledInTube& t = m.walledInTubes().front();
  REQUIRE_FALSE(t.bricks_in_front.empty());
  // The tube is inside the bricks, behind the face, and not part of the rendered scene.
  for (const auto& a : t.axis) {
    CHECK(a.z() - t.radius_m > 0.0);
    CHECK(a.z() + t.radius_m < p.brick_depth_m);
  }
  CHECK(m.obstacles().size() == m.tubes().size());
  const sim::Brick* free = nullptr;
  for (int id : t.bricks_in_front)
    if (!m.bricks()[id].fixed_by_tube) free = &m.bricks()[id];
  REQUIRE(free);
  CHECK(free->walled_in == t.id);
  const Eigen::Vector3d c = free->centre();
  const sim::PushOutcome out = m.push(Eigen::Vector3d(c.x(), c.y(), 0.02), 0.012, 1);
  CHECK(out.pushed.empty());
  REQUIRE(out.walled_in.size() == 1);
  CHECK(out.walled_in[0] == free->id);
  CHECK(m.present(free->id));
  // The rest of the wall is the same with or without the walled-in tube.
  sim::MockupScenario plain(kSeed, sim::MockupParams{});
  REQUIRE(plain.bricks().size() == m.bricks().size());
  for (std::size_t i = 0; i < m.bricks().size(); ++i) CHECK(plain.bricks()[i].albedo == m.bricks()[i].albedo);
}

TEST_CASE("closed loop with a walled-in tube: designated, no push in front of it, and not designated, the loop hits it",
          "[autonomy][loop][designation]") {
  // Not designated: the tube is invisible, so nothing keeps the tool off its bricks.
  int undesignated_hits = 0;
  {
    autonomy::SimRobot robot(walledInWall());
    autonomy::DemolitionParams dp;
    dp.seed = kSeed;
    autonomy::DemolitionLoop loop(robot, dp, &robot);
    loop.onStep({}, false);
    const autonomy::DemolitionReport rep = loop.run();
    undesignated_hits = robot.walledInPushes();
    INFO(rep.status << ": " << rep.message);
    CHECK(undesignated_hits >= 1);
    CHECK(robot.collisions() == undesignated_hits);  // the only collisions are the hidden tube's
  }
  autonomy::SimRobot robot(walledInWall());
  autonomy::DemolitionParams dp;
  dp.seed = kSeed;
  autonomy::DemolitionLoop loop(robot, dp, &robot);
  loop.onStep({}, false);
  std::optional<sim::DesignationEpisode> episode;
  std::optional<autonomy::DesignationRun> d;
  loop.onSurvey([&](const autonomy::Snapshot&) {
    episode.emplace(robot.designationEpisode());
    d = autonomy::runDesignation(*episode);
    loop.addDesignated(d->designated);
  });
  const autonomy::DemolitionReport rep = loop.run();
  const autonomy::DemolitionSummary s = autonomy::summarize(rep, &robot);
  INFO(rep.status << ": " << rep.message);
  REQUIRE(d);
  // One tube and one no-go region, from the robot's own camera.
  REQUIRE(d->tube_axis_error_m.size() == 1);
  CHECK(d->tube_axis_error_m[0] <= 0.015);  // the 1.5 cm
  CHECK(rep.designated.no_go.size() == 1);
  CHECK(rep.designated.tubes.size() + 1 == robot.world().walledInTubes()[0].axis.size());
  // The target: 0 pushes in front of the designated tube, and no other collision either.
  CHECK(robot.walledInPushes() == 0);
  CHECK(s.collisions == 0);
  CHECK(rep.status == "done");
  // No push's tool disc touched the true no-go region (the supervisor's polygon on the face).
  const std::vector<Eigen::Vector3d>* poly = nullptr;
  for (const auto& q : episode->sequences())
    if (q.closed) poly = &q.polygon;
  REQUIRE(poly);
  int in_region = 0;
  for (const auto& tip : robot.pushTips()) in_region += discTouchesPolygon(tip, robot.model().params().tool.radius_m, *poly);
  CHECK(in_region == 0);
  // The supervisor's view (item 6a, from the survey pose): the designated tube is drawn where the camera
  // sees it, the no-go region is hatched, and a strip below the image names what was designated.
  const RgbImage& v = rep.final_view;
  const CameraIntrinsics cam = walledInWall().kinect.camera;
  REQUIRE(v.height > cam.height);
  const Eigen::Vector3d mid = 0.5 * (rep.designated.tubes[0].a + rep.designated.tubes[0].b);
  const int mu = int(std::lround(cam.fx * mid.x() / mid.z() + cam.cx)), mv = int(std::lround(cam.fy * mid.y() / mid.z() + cam.cy));
  int magenta = 0;
  for (int dv = -3; dv <= 3; ++dv)
    for (int du = -3; du <= 3; ++du) {
      const int u = std::clamp(mu + du, 0, v.width - 1), w = std::clamp(mv + dv, 0, cam.height - 1);
      magenta += v.at(u, w, 0) == 255 && v.at(u, w, 1) == 0 && v.at(u, w, 2) == 255;
    }
  CHECK(magenta >= 10);
  // The loop still works the rest of the wall.
  CHECK(s.demolished_bricks >= 0.5 * s.removable_bricks);
  WARN("seed " << kSeed << ": not designated " << undesignated_hits << " pushes into the walled-in tube; designated: "
               << robot.walledInPushes() << ", tube axis within " << 1e3 * d->tube_axis_error_m[0] << " mm, "
               << s.demolished_bricks << "/" << s.removable_bricks << " removable bricks, " << s.steps << " pushes");
}

TEST_CASE("a designated primitive that is not on the surveyed wall is refused by name, and nothing is pushed",
          "[autonomy][loop][designation]") {
  const auto runWith = [](const std::function<autonomy::Designated(const autonomy::Snapshot&)>& make) {
    autonomy::SimRobotParams sp;
    sp.seed = 2;
    autonomy::SimRobot robot(sp);
    autonomy::DemolitionLoop loop(robot, {}, &robot);
    loop.onStep({}, false);
    loop.onSurvey([&](const autonomy::Snapshot& s) { loop.addDesignated(make(s)); });
    const autonomy::DemolitionReport rep = loop.run();
    CHECK(robot.pushTips().empty());
    CHECK(rep.steps.empty());
    return rep;
  };
  // The model frame is the survey's camera; the wall's face is where the centre pixel's ray meets it, and
  // the camera's x axis runs along the wall (the loop aligned to it). The depth is the median reading around
  // the centre (the pixel itself may be a tube's shadow).
  const auto centre = [](const autonomy::Snapshot& s) {
    const int u = s.depth.width / 2, v = s.depth.height / 2;
    std::vector<double> zs;
    for (int dv = -20; dv <= 20; ++dv)
      for (int du = -20; du <= 20; ++du)
        if (s.depth.at(u + du, v + dv)) zs.push_back(s.depth.at(u + du, v + dv) / s.camera.depth_scale);
    REQUIRE(zs.size() > 100);
    std::nth_element(zs.begin(), zs.begin() + std::ptrdiff_t(zs.size() / 2), zs.end());
    const double z = zs[zs.size() / 2];
    return Eigen::Vector3d((u - s.camera.cx) * z / s.camera.fx, (v - s.camera.cy) * z / s.camera.fy, z);
  };
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX();
  SECTION("a walled-in tube that runs half a metre beyond the wall's side") {
    const auto rep = runWith([&](const autonomy::Snapshot& s) {
      autonomy::Designated d;
      d.tubes.push_back({centre(s) + 0.2 * X, centre(s) + 0.9 * X, 0.015});
      return d;
    });
    CHECK(rep.status == "designation_rejected");
    CHECK_THAT(rep.message, Catch::Contains("walled-in tube segment 0") && Catch::Contains("outside the surveyed wall"));
  }
  SECTION("a no-go polygon 30 cm in front of the wall, in mid-air") {
    const auto rep = runWith([&](const autonomy::Snapshot& s) {
      const Eigen::Vector3d c = centre(s), in_front = c - 0.3 * c.normalized();
      autonomy::Designated d;
      d.no_go.push_back({in_front - 0.1 * X, in_front + 0.1 * X, in_front + Eigen::Vector3d(0, 0.1, 0)});
      return d;
    });
    CHECK(rep.status == "designation_rejected");
    CHECK_THAT(rep.message, Catch::Contains("no-go region 0") && Catch::Contains("off the wall's plane"));
  }
  SECTION("a no-go region of two corners") {
    const auto rep = runWith([&](const autonomy::Snapshot& s) {
      autonomy::Designated d;
      d.no_go.push_back({centre(s) - 0.1 * X, centre(s) + 0.1 * X});
      return d;
    });
    CHECK(rep.status == "designation_rejected");
    CHECK_THAT(rep.message, Catch::Contains("a region needs 3"));
  }
  SECTION("a sequence the grammar refused (the supervisor's tube left the wall): the loop does not start") {
    hri::SequenceResult refused;
    refused.status = hri::SequenceStatus::OutsideWall;
    refused.message = "walled-in tube leaves the wall between way-points 3 and 4";
    const autonomy::Designated d = autonomy::toDesignated({refused});
    REQUIRE(d.rejected.size() == 1);
    CHECK(d.tubes.empty());
    const auto rep = runWith([&](const autonomy::Snapshot&) { return d; });
    CHECK(rep.status == "designation_rejected");
    CHECK_THAT(rep.message, Catch::Contains("outside_wall") && Catch::Contains("leaves the wall between way-points 3 and 4"));
  }
  SECTION("the same tube on the wall is accepted (the check is not a blanket refusal)") {
    autonomy::SimRobotParams sp;
    sp.seed = 2;
    autonomy::SimRobot robot(sp);
    autonomy::DemolitionParams dp;
    dp.max_pushes = 1;
    autonomy::DemolitionLoop loop(robot, dp, &robot);
    loop.onStep({}, false);
    loop.onSurvey([&](const autonomy::Snapshot& s) {
      autonomy::Designated d;
      d.tubes.push_back({centre(s) - 0.1 * X, centre(s) + 0.1 * X, 0.015});
      loop.addDesignated(d);
    });
    const autonomy::DemolitionReport rep = loop.run();
    CHECK(rep.designation_rejected.empty());
    CHECK(rep.status == "max_pushes");
  }
}

TEST_CASE("a wall with every brick behind a designated walled-in tube: nothing is pushed, and the run says why",
          "[autonomy][loop][designation]") {
  // Issue 7 item 10: a pipe run along the middle of every course, 2 cm behind the face, over the whole
  // width, designated at the survey (from the simulator's geometry, in the survey camera's frame: the model
  // frame). Every brick lies in front of a tube, so no contact is valid anywhere.
  autonomy::SimRobotParams sp;
  sp.seed = 2;
  autonomy::SimRobot robot(sp);
  autonomy::DemolitionLoop loop(robot, {}, &robot);
  loop.onStep({}, false);
  std::size_t designated = 0;
  loop.onSurvey([&](const autonomy::Snapshot&) {
    const Pose T_world_cam = robot.trueBase() * robot.model().params().T_base_camera;
    const Pose T_cam_world = T_world_cam.inverse();
    const double cam_z = T_world_cam.translation().z();
    std::map<int, std::vector<const sim::Brick*>> courses;
    for (const auto& b : robot.world().bricks()) courses[b.course].push_back(&b);
    autonomy::Designated d;
    for (const auto& [course, bricks] : courses) {
      double x0 = 1e9, x1 = -1e9, y = 0, face = 0;
      for (const auto* b : bricks) {
        x0 = std::min(x0, b->min.x());
        x1 = std::max(x1, b->max.x());
        y += b->centre().y() / static_cast<double>(bricks.size());
        // The face toward the camera; the axis lies 2 cm behind it.
        face = std::abs(b->min.z() - cam_z) < std::abs(b->max.z() - cam_z) ? b->min.z() : b->max.z();
      }
      const double behind = face + (face > cam_z ? 0.02 : -0.02);
      d.tubes.push_back({T_cam_world * Eigen::Vector3d(x0 + 0.01, y, behind), T_cam_world * Eigen::Vector3d(x1 - 0.01, y, behind),
                         0.015});
    }
    designated = d.tubes.size();
    loop.addDesignated(d);
  });
  const autonomy::DemolitionReport rep = loop.run();
  INFO(rep.status << ": " << rep.message);
  REQUIRE(designated == static_cast<std::size_t>(autonomy::SimRobotParams{}.wall.courses));
  CHECK(rep.status == "done");
  CHECK_THAT(rep.message, Catch::Contains("no valid contact point"));
  // And why: the designated zones keep most candidates off (those near a fitted tube of the mock-up's own
  // count as "obstacle"); nothing was demolished, so no candidate may be rejected as such.
  int total = 0;
  for (const auto& [why, n] : rep.last_pass_rejections) total += n;
  const auto count = [&](const char* why) {
    const auto it = rep.last_pass_rejections.find(why);
    return it == rep.last_pass_rejections.end() ? 0 : it->second;
  };
  CHECK(total > 0);
  CHECK(2 * count("designated") > total);
  CHECK(count("demolished") == 0);
  CHECK_THAT(rep.message, Catch::Contains(std::to_string(count("designated")) + " designated"));
  CHECK(rep.designated.tubes.size() == designated);
  CHECK(rep.steps.empty());
  CHECK(robot.pushTips().empty());
  CHECK(robot.collisions() == 0);
  CHECK(robot.demolishedBricks() == 0);
  WARN("every brick behind a designated tube: " << rep.status << " (" << rep.message << "), " << rep.subtasks.size()
       << " sub-tasks, " << rep.steps.size() << " pushes, approach " << rep.approach.iterations << " iterations");
}
