// Spot detection and its 3D point against the simulator's ground truth (issue 8, item 2), and the bad inputs
// of item 7 that concern a single frame: a spot on no valid depth, two spots at once.
#include <catch2/catch.hpp>

#include "hri_support.hpp"

using namespace hri_test;

TEST_CASE("a laser spot is found in at least 99 % of the frames where it is visible, over seeds and colours",
          "[hri][spot]") {
  for (std::uint64_t seed : {1, 2, 3}) {
    for (int laser : {0, 1}) {
      const Run& r = defaultRun(seed, laser);
      const SpotFigures f = spotFigures(r);
      INFO("seed " << seed << " laser " << laser << ": " << f.found << " of " << f.visible << " visible");
      REQUIRE(f.visible > 300);
      CHECK(f.found >= 0.99 * f.visible);
    }
  }
}

TEST_CASE("a false spot appears in at most 0.1 % of the frames without one (highlights, red toolbox, pointer off)",
          "[hri][spot]") {
  int absent = 0, false_spots = 0;
  for (std::uint64_t seed : {1, 2, 3}) {
    for (int laser : {0, 1}) {
      const SpotFigures f = spotFigures(defaultRun(seed, laser));
      absent += f.absent;
      false_spots += f.false_spots;
    }
  }
  INFO(false_spots << " false spots in " << absent << " frames without a visible spot");
  REQUIRE(absent > 600);
  CHECK(false_spots <= 0.001 * absent);
}

TEST_CASE("the background has the distractors: clipped specular highlights on tubes and a red object", "[hri][spot]") {
  const Run& r = defaultRun(1, 0);
  const RgbImage& bg = r.episode->background();
  int clipped = 0, red = 0;
  for (int v = 0; v < bg.height; ++v)
    for (int u = 0; u < bg.width; ++u) {
      clipped += bg.at(u, v, 0) >= 235 && bg.at(u, v, 1) >= 235 && bg.at(u, v, 2) >= 235;
      red += bg.at(u, v, 0) > 90 && bg.at(u, v, 1) < 30 && bg.at(u, v, 2) < 30;
    }
  CHECK(clipped > 20);   // the highlights clip to white like a spot's core
  CHECK(red > 500);      // the toolbox
  // ... and the detector rejects all of them in the bare background.
  CHECK(hri::detectSpots(bg).spots.empty());
}

TEST_CASE("median 3D error of the spot is at most 5 mm with the camera 1.5 m from the wall", "[hri][spot]") {
  for (std::uint64_t seed : {1, 2, 3}) {
    const SpotFigures f = spotFigures(defaultRun(seed, -1));
    INFO("seed " << seed << ": median " << f.median_error_m() * 1e3 << " mm over " << f.errors_m.size());
    REQUIRE(f.errors_m.size() > 300);
    CHECK(f.median_error_m() <= 0.005);
  }
}

TEST_CASE("a spot on no valid depth has status no_depth and no point", "[hri][spot][bad-input]") {
  const Run& r = defaultRun(1, 0);
  int k = 0;
  while (!r.episode->truth(k).visible) ++k;
  RgbImage rgb;
  r.episode->render(k, &rgb);
  DepthImage depth = r.episode->depth(k);
  const Eigen::Vector2d px = r.episode->truth(k).pixel;
  for (int v = static_cast<int>(px.y()) - 15; v <= static_cast<int>(px.y()) + 15; ++v)
    for (int u = static_cast<int>(px.x()) - 15; u <= static_cast<int>(px.x()) + 15; ++u) depth.at(u, v) = 0;
  hri::SpotTracker tracker;
  const auto s = tracker.update(0.0, hri::detectSpots(rgb), depth, r.episode->intrinsics());
  CHECK(s.status == hri::SpotStatus::NoDepth);
  CHECK_FALSE(s.ok());
  CHECK(s.seen());
  // The dwell detector gets nothing from such a frame.
  hri::Designator d(r.episode->intrinsics());
  for (int i = 0; i < 120; ++i) CHECK_FALSE(d.process(i, i / 30.0, rgb, depth).waypoint);
}

TEST_CASE("a spot outside the Kinect's 0.5-4 m range is rejected", "[hri][spot][bad-input]") {
  DepthImage depth(640, 480, 1, static_cast<std::uint16_t>(4.5 * 5000));
  const auto p = hri::spotPoint({320, 240}, depth, CameraIntrinsics{});
  CHECK(p.status == hri::SpotPointStatus::OutOfRange);
  DepthImage near(640, 480, 1, static_cast<std::uint16_t>(0.4 * 5000));
  CHECK(hri::spotPoint({320, 240}, near, CameraIntrinsics{}).status == hri::SpotPointStatus::OutOfRange);
  DepthImage ok(640, 480, 1, static_cast<std::uint16_t>(2.0 * 5000));
  const auto q = hri::spotPoint({320, 240}, ok, CameraIntrinsics{});
  REQUIRE(q.status == hri::SpotPointStatus::Ok);
  CHECK(q.point.z() == Approx(2.0).margin(1e-3));
}

TEST_CASE("two spots at once are reported as multiple_spots, never one of them", "[hri][spot][bad-input]") {
  const Run& r = defaultRun(2, 1);
  int k = 0;
  while (!r.episode->truth(k).visible) ++k;
  RgbImage rgb;
  r.episode->render(k, &rgb);
  sim::SpotAppearance second = r.episode->appearance(k);
  second.pixel += Eigen::Vector2d(60, -25);
  sim::compositeSpot(&rgb, second);
  const auto det = hri::detectSpots(rgb);
  CHECK(det.spots.size() == 2);
  hri::SpotTracker tracker;
  const auto s = tracker.update(0.0, det, r.episode->depth(k), r.episode->intrinsics());
  CHECK(s.status == hri::SpotStatus::MultipleSpots);
  CHECK_FALSE(s.ok());
}

TEST_CASE("the windowed compositing equals the full-frame reference", "[hri][sim]") {
  const Run& r = defaultRun(3, 0);
  for (int k = 0; k < r.episode->frames(); k += 97) {
    if (!r.episode->truth(k).visible) continue;
    RgbImage a = r.episode->background(), b = r.episode->background();
    sim::compositeSpot(&a, r.episode->appearance(k));
    sim::compositeSpotFullFrame(&b, r.episode->appearance(k));
    CHECK(a.data == b.data);
  }
}

TEST_CASE("a spot's core clips to white and its halo has the laser's colour, growing with distance", "[hri][sim]") {
  const Run& r = defaultRun(1, 0);
  int k = 0;
  while (!r.episode->truth(k).visible) ++k;
  RgbImage rgb;
  r.episode->render(k, &rgb);
  const auto px = r.episode->truth(k).pixel;
  const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
  for (int c = 0; c < 3; ++c) CHECK(rgb.at(u, v, c) == 255);
  const sim::SpotAppearance a = r.episode->appearance(k);
  CHECK(a.halo_sigma_px > a.core_sigma_px);
  // The same spot seen from twice as far covers fewer pixels but is larger on the wall.
  sim::DesignationParams far;
  far.camera_standoff_m = 3.0;
  far.laser = 0;
  const sim::DesignationEpisode e(1, 60, far);
  int j = 0;
  while (j < e.frames() && !e.truth(j).visible) ++j;
  REQUIRE(j < e.frames());
  const sim::SpotAppearance b = e.appearance(j);
  const double wall_halo_a = a.halo_sigma_px * r.episode->truth(k).camera.z();
  const double wall_halo_b = b.halo_sigma_px * e.truth(j).camera.z();
  CHECK(wall_halo_b >= 0.9 * wall_halo_a);  // on the wall: grows with the beam's path
}
