// The gesture grammar (issue 8, item 4) and its bad inputs (item 7): open sequences become walled-in tubes,
// closed ones no-go regions; one way-point, a degenerate polygon, way-points off the wall plane and a
// primitive that leaves the wall end with a status and no primitive.
#include <catch2/catch.hpp>

#include "hri_support.hpp"

using namespace hri_test;

namespace {
// A flat wall 1.5 m from the camera, 60 x 40 cm around the optical axis, with the room 1.5 m behind it.
DepthImage flatWall(const CameraIntrinsics& cam) {
  DepthImage d(cam.width, cam.height, 1, 0);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const double x = (u - cam.cx) / cam.fx * 1.5, y = (v - cam.cy) / cam.fy * 1.5;
      const bool wall = std::abs(x) < 0.3 && std::abs(y) < 0.2;
      d.at(u, v) = static_cast<std::uint16_t>(std::lround((wall ? 1.5 : 3.0) * cam.depth_scale));
    }
  return d;
}
hri::Waypoint wp(int i, double x, double y, double t) {
  hri::Waypoint w;
  w.index = i;
  w.point = Eigen::Vector3d(x, y, 1.5);
  w.time_s = t;
  return w;
}
}  // namespace

TEST_CASE("an open sequence becomes a walled-in tube behind the surface, a closed one a no-go polygon",
          "[hri][gesture]") {
  const CameraIntrinsics cam;
  const DepthImage depth = flatWall(cam);
  const hri::DepthWall wall(depth, cam);
  hri::GestureGrammar g;
  CHECK_FALSE(g.addWaypoint(wp(0, -0.1, 0.0, 3), wall));
  CHECK_FALSE(g.addWaypoint(wp(1, 0.1, 0.0, 6), wall));
  CHECK_FALSE(g.tick(7.0, false, wall));
  const auto tube = g.tick(8.0, false, wall);  // off for 2 s > 1.5 s: the sequence ends
  REQUIRE(tube);
  REQUIRE(tube->status == hri::SequenceStatus::Tube);
  REQUIRE(tube->primitive);
  const auto& p = *tube->primitive;
  CHECK(p.kind == hri::PrimitiveKind::WalledInTube);
  REQUIRE(p.points.size() == 2);
  CHECK(p.points[0].z() == Approx(1.52).margin(1e-3));  // 2 cm behind the surface, away from the camera
  REQUIRE(p.capsules().size() == 1);
  CHECK(p.capsules()[0].radius == Approx(0.015));

  CHECK_FALSE(g.addWaypoint(wp(2, -0.1, -0.1, 10), wall));
  CHECK_FALSE(g.addWaypoint(wp(3, 0.1, -0.1, 13), wall));
  CHECK_FALSE(g.addWaypoint(wp(4, 0.1, 0.1, 16), wall));
  const auto region = g.addWaypoint(wp(5, -0.095, -0.098, 19), wall);  // back at the first: closes at once
  REQUIRE(region);
  REQUIRE(region->status == hri::SequenceStatus::NoGo);
  REQUIRE(region->primitive->points.size() == 3);
  CHECK(region->primitive->containsOnWall({0.05, -0.05, 1.5}));
  CHECK_FALSE(region->primitive->containsOnWall({-0.05, 0.05, 1.5}));
}

TEST_CASE("a sequence of one way-point gives a status and no primitive", "[hri][gesture][bad-input]") {
  const CameraIntrinsics cam;
  const DepthImage depth = flatWall(cam);
  const hri::DepthWall wall(depth, cam);
  hri::GestureGrammar g;
  g.addWaypoint(wp(0, 0.0, 0.0, 3), wall);
  const auto r = g.finish(4.0, wall);
  REQUIRE(r);
  CHECK(r->status == hri::SequenceStatus::SingleWaypoint);
  CHECK_FALSE(r->primitive);
  CHECK_THAT(r->message, Catch::Contains("one way-point"));
}

TEST_CASE("returning to the first way-point after one other is a degenerate polygon", "[hri][gesture][bad-input]") {
  const CameraIntrinsics cam;
  const DepthImage depth = flatWall(cam);
  const hri::DepthWall wall(depth, cam);
  hri::GestureGrammar g;
  g.addWaypoint(wp(0, 0.0, 0.0, 3), wall);
  g.addWaypoint(wp(1, 0.1, 0.0, 6), wall);
  const auto r = g.addWaypoint(wp(2, 0.005, 0.0, 9), wall);
  REQUIRE(r);
  CHECK(r->status == hri::SequenceStatus::DegeneratePolygon);
  CHECK_FALSE(r->primitive);
}

TEST_CASE("a tube that leaves the wall, or way-points off its plane, give a status and no primitive",
          "[hri][gesture][bad-input]") {
  const CameraIntrinsics cam;
  const DepthImage depth = flatWall(cam);
  const hri::DepthWall wall(depth, cam);
  {
    // Both ends on the wall, but the run passes beyond its right edge? No: beyond its top edge.
    hri::GestureGrammar g;
    g.addWaypoint(wp(0, -0.25, -0.15, 3), wall);
    g.addWaypoint(wp(1, 0.0, -0.35, 6), wall);  // this one is on the room wall, 1.5 m behind
    g.addWaypoint(wp(2, 0.25, -0.15, 9), wall);
    const auto r = g.finish(10, wall);
    REQUIRE(r);
    CHECK((r->status == hri::SequenceStatus::NotPlanar || r->status == hri::SequenceStatus::OutsideWall));
    CHECK_FALSE(r->primitive);
  }
  {
    // Ends on the wall; a no-go polygon whose corner lies beyond the wall's edge (its reading is the room).
    DepthImage holed = depth;
    for (int v = 200; v < 280; ++v)
      for (int u = 300; u < 340; ++u) holed.at(u, v) = static_cast<std::uint16_t>(3.0 * cam.depth_scale);
    const hri::DepthWall w2(holed, cam);
    hri::GestureGrammar g;
    g.addWaypoint(wp(0, -0.15, 0.0, 3), w2);
    g.addWaypoint(wp(1, 0.15, 0.0, 6), w2);  // the straight run crosses the hole at the centre
    const auto r = g.finish(10, w2);
    REQUIRE(r);
    CHECK(r->status == hri::SequenceStatus::OutsideWall);
    CHECK_FALSE(r->primitive);
    CHECK_THAT(r->message, Catch::Contains("leaves the wall"));
  }
}

TEST_CASE("the designated tube's axis lies within 1.5 cm of the true walled-in tube", "[hri][gesture]") {
  int tubes = 0;
  for (std::uint64_t seed : {1, 2, 3, 4}) {
    const Run& r = defaultRun(seed, -1);
    const Pose T_cw = r.episode->camera().inverse();
    for (const auto& s : r.sequences) {
      if (s.status != hri::SequenceStatus::Tube) continue;
      // The true tube its way-points were designated on: the sequence of their dwells.
      double best = 1e9;
      for (const auto& t : r.episode->scenario().walledInTubes()) {
        std::vector<Eigen::Vector3d> axis;
        for (const auto& a : t.axis) axis.push_back(T_cw * a);
        double worst = 0;
        for (const auto& q : s.primitive->points) worst = std::max(worst, polylineDistance(q, axis));
        // ... and every point of the designated axis, sampled at 1 cm.
        for (std::size_t i = 1; i < s.primitive->points.size(); ++i)
          for (double u = 0; u <= 1.0; u += 0.05)
            worst = std::max(worst, polylineDistance(s.primitive->points[i - 1] +
                                                         u * (s.primitive->points[i] - s.primitive->points[i - 1]),
                                                     axis));
        best = std::min(best, worst);
      }
      INFO("seed " << seed << ": designated axis within " << best * 1e3 << " mm of the true tube");
      CHECK(best <= 0.015);
      ++tubes;
    }
  }
  CHECK(tubes >= 3);
}

TEST_CASE("the walled-in tubes are invisible to the camera and listed with the bricks in front of them", "[hri][sim]") {
  const Run& r = defaultRun(1, -1);
  const auto& tubes = r.episode->scenario().walledInTubes();
  REQUIRE_FALSE(tubes.empty());
  for (const auto& t : tubes) {
    CHECK_FALSE(t.bricks_in_front.empty());
    for (const auto& a : t.axis) {
      CHECK(a.z() - t.radius_m > 0.0);  // behind the front face z = 0
      CHECK(a.z() + t.radius_m < r.episode->scenario().mockup().params().brick_depth_m);
    }
  }
  // No label of the background is on a walled-in tube: the labels hold the visible tubes only.
  int obstacle = 0;
  for (auto l : r.episode->labels().data) obstacle += l == kObstacle;
  CHECK(obstacle > 0);
}
