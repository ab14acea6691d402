// The superficial and volumetric diff against exact ground truth: synthetic Kinect frames of a wall with
// analytically known excavations (synthetic.hpp). Tolerances are justified next to each check.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "demoseg/change/diff.hpp"
#include "demoseg/core/error.hpp"
#include "synthetic.hpp"

using namespace demoseg;
using namespace demoseg::change;
using test::Box;
using test::SyntheticWall;

namespace {

// A brick of the paper's mock-up (Fig. 8): 7 x 4.5 x 3.5 cm, pushed out of the wall face.
Box brick(double x, double y, double wall_z = 1.0) {
  return {Eigen::Vector3d(x, y, wall_z), Eigen::Vector3d(x + 0.07, y + 0.045, wall_z + 0.035)};
}

DiffResult diffPair(const SyntheticWall& before, const SyntheticWall& after, const Pose& T_w_b, const Pose& T_w_a,
                    DiffParams params = {}, int seed_b = 1, int seed_a = 2) {
  DiffInput<pcl::PointXYZ> in;
  in.before = before.cloud(T_w_b, seed_b);
  in.after = after.cloud(T_w_a, seed_a);
  in.T_before_after = T_w_b.inverse() * T_w_a;
  in.plane = before.plane().transformed(T_w_b.inverse());
  return ChangeDetector(params).run(in);
}

}  // namespace

TEST_CASE("a pushed-out brick's front area is measured within 3 % at any offset to the voxel grid", "[change][area]") {
  // Tolerance: the area counts pixels per leaf cell, so its error is the pixel quantization along the rim
  // (pitch 1.7 mm at 1 m: at most ~1/2 pixel row on a 23 cm perimeter, 2 cm^2 = 6 % worst case, about a
  // third of that on average) plus noise-driven misvotes; 3 % holds at every offset tried.
  SyntheticWall before, after;
  for (double offset : {0.0, 0.0025, 0.005, 0.0075}) {
    after.boxes = {brick(-0.03 + offset, -0.02 + offset)};
    const auto r = diffPair(before, after, Pose::Identity(), Pose::Identity());
    INFO("offset " << offset << " area " << r.area_m2 * 1e4 << " cm^2");
    REQUIRE(r.status == DiffResult::Status::Ok);
    REQUIRE(r.regions.size() == 1);
    CHECK(r.area_m2 == Approx(0.07 * 0.045).epsilon(0.03));
    // Centroid of the brick face, to a pixel row or two (1.7 mm each).
    const Eigen::Vector3d c(-0.03 + offset + 0.035, -0.02 + offset + 0.0225, 1.0);
    CHECK((r.regions[0].centroid - c).norm() < 0.003);
  }
}

TEST_CASE("an unchanged noisy pair reports at most 1 cm^2 of false area", "[change][noise]") {
  // Two independent noise draws of the same scene, at 1 m (sigma 1.4 mm) and at 2 m (sigma 5.7 mm).
  for (double z : {1.0, 2.0}) {
    SyntheticWall wall;
    wall.wall_z = z;
    wall.boxes = {brick(0.1, 0.05, z)};  // an old hole, present in both frames
    wall.pillars = {{-0.15, z - 0.1, 0.02}};
    for (int seed = 0; seed < 3; ++seed) {
      const auto r = diffPair(wall, wall, Pose::Identity(), Pose::Identity(), {}, 10 + seed, 20 + seed);
      INFO("z " << z << " seed " << seed << " area " << r.area_m2 * 1e4 << " cm^2, seen through " << r.seen_through);
      CHECK(r.area_m2 <= 1e-4);
      CHECK(r.volume_convex_m3 <= 1e-6);
    }
  }
}

TEST_CASE("two bricks far apart are two regions with their own areas", "[change][regions]") {
  SyntheticWall before, after;
  after.boxes = {brick(-0.2, -0.1), brick(0.12, 0.05)};
  const auto r = diffPair(before, after, Pose::Identity(), Pose::Identity());
  REQUIRE(r.regions.size() == 2);
  for (const auto& reg : r.regions) CHECK(reg.area_m2 == Approx(0.07 * 0.045).epsilon(0.03));
  CHECK(r.area_m2 == Approx(2 * 0.07 * 0.045).epsilon(0.03));
}

TEST_CASE("a region the after frame cannot see is unobserved, not demolished", "[change][visibility]") {
  SyntheticWall before, after;
  after.boxes = {brick(-0.03, -0.02)};
  DiffInput<pcl::PointXYZ> in;
  in.before = before.cloud(Pose::Identity(), 1);
  auto a = after.cloud(Pose::Identity(), 2);
  // Knock out every reading of the after frame over the brick (a dropout, glare): no evidence of removal.
  for (auto& p : *a)
    if (p.x > -0.04 && p.x < 0.05 && p.y > -0.03 && p.y < 0.035) p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
  in.after = a;
  in.plane = before.plane();
  const auto r = ChangeDetector().run(in);
  CHECK(r.area_m2 == 0.0);
  CHECK(r.status == DiffResult::Status::NoChange);
  CHECK(r.unobserved > 1000);
}

TEST_CASE("a moving camera with the true transform measures the same brick within 3 %", "[change][frames]") {
  SyntheticWall before, after;
  after.boxes = {brick(-0.03, -0.02)};
  const Pose T_w_a = test::cameraPose({0.10, -0.02, 0.05}, 5.0 * M_PI / 180.0);
  const auto r = diffPair(before, after, Pose::Identity(), T_w_a);
  INFO("area " << r.area_m2 * 1e4 << " cm^2");
  REQUIRE(r.regions.size() == 1);
  CHECK(r.area_m2 == Approx(0.07 * 0.045).epsilon(0.03));
  // And from a before frame that is not the world frame (the diff lives in before's frame), 9 degrees and
  // 16 cm apart. 5 %: the after rays now graze the pocket's side wall, which hides a band of tolerance x
  // tan(12 deg) = 1.3 mm along one 4.5 cm edge (3 %) from the see-through test.
  const Pose T_w_b = test::cameraPose({-0.05, 0.0, -0.1}, -4.0 * M_PI / 180.0);
  const auto r2 = diffPair(before, after, T_w_b, T_w_a);
  INFO("area " << r2.area_m2 * 1e4 << " cm^2");
  CHECK(r2.area_m2 == Approx(0.07 * 0.045).epsilon(0.05));
}

namespace {
// Courses of 5 cm (the 1.0 x 0.6 m wall's bricks) with the wall's foot at y = 0.30 (the world's y points
// down): course k spans y in [0.25 - 0.05 k, 0.30 - 0.05 k].
Courses fiveCmCourses() { return {Eigen::Vector3d(0, -1, 0), -0.30, 0.05}; }
// The brick of course 2 (y 0.15-0.20) at x in [-0.05, 0.05], 4 cm deep, and a 32 mm conduit 2 cm in front
// of the wall along the course above it: its underside hides the brick's top from a camera above.
Box course2Brick() { return {Eigen::Vector3d(-0.05, 0.15, 1.0), Eigen::Vector3d(0.05, 0.20, 1.04)}; }
}  // namespace

TEST_CASE("a brick a conduit partly hides is completed to its course, and nothing else is", "[change][area][occlusion]") {
  SyntheticWall before, after;
  before.rails = after.rails = {{0.14, 0.98, 0.016}};
  after.boxes = {course2Brick()};
  const double truth = 0.10 * 0.05;
  // What the camera at the origin cannot see of the brick: down to where its ray tangent to the conduit's
  // underside meets the wall. A ray y = k z touches the circle (y - 0.14)^2 + (z - 0.98)^2 = r^2 when
  // |k 0.98 - 0.14| / sqrt(1 + k^2) = r; the lower root, at z = 1, is the hidden band's lower edge.
  const double r = 0.016, yc = 0.14, zc = 0.98;
  const double A = zc * zc - r * r, Bq = -2 * zc * yc, C = yc * yc - r * r;
  const double k = (-Bq + std::sqrt(Bq * Bq - 4 * A * C)) / (2 * A);
  const double visible = 0.10 * (0.20 - k * 1.0);
  REQUIRE(visible / truth == Approx(0.82).margin(0.03));  // the setup hides ~18 % of the brick
  const auto plain = diffPair(before, after, Pose::Identity(), Pose::Identity());
  INFO("without courses " << plain.area_m2 * 1e4 << " cm^2, visible " << visible * 1e4 << " cm^2");
  REQUIRE(plain.regions.size() == 1);
  // 4 %: the rim tolerance of the first test, plus the pocket's floor that a ray grazes within the 5 mm
  // see-through tolerance at its bottom edge (1 mm of 50 at this 1 in 5 slope).
  CHECK(plain.area_m2 == Approx(visible).epsilon(0.04));
  CHECK(plain.occlusion_fill_m2 == 0.0);

  DiffInput<pcl::PointXYZ> in;
  in.before = before.cloud(Pose::Identity(), 1);
  in.after = after.cloud(Pose::Identity(), 2);
  in.plane = before.plane();
  const auto done = ChangeDetector().run(in, fiveCmCourses());
  INFO("with courses " << done.area_m2 * 1e4 << " cm^2 (fill " << done.occlusion_fill_m2 * 1e4 << " cm^2)");
  REQUIRE(done.regions.size() == 1);
  // The hidden band is filled to the course line and no further: the conduit also hides 2.4 cm of the
  // intact course above, which a fill past the line would add (+50 %). 4 %: as above (the strips lend the
  // visible part's fraction, floor graze included, to the hidden part).
  CHECK(done.area_m2 == Approx(truth).epsilon(0.04));
  CHECK(done.occlusion_fill_m2 == Approx(truth - visible).epsilon(0.2));
  CHECK(done.face_area_m2 == Approx(done.area_m2).epsilon(1e-9));
  CHECK(done.regions[0].occlusion_fill_m2 == done.occlusion_fill_m2);
  REQUIRE(done.course_phase_m);
  CHECK(std::abs(*done.course_phase_m) < 0.003);  // the edges' rim biases, inward at top and bottom, cancel

  // A foot given 9 mm off (the loop's floor line, seen from afar under a tilt read to half a degree, is
  // off by that much): the lines are measured on the hole's edges, and the fill is the same.
  for (const double off : {-0.009, 0.009}) {
    Courses shifted = fiveCmCourses();
    shifted.foot += off;
    const auto moved = ChangeDetector().run(in, shifted);
    INFO("foot off by " << off * 1e3 << " mm: " << moved.area_m2 * 1e4 << " cm^2");
    REQUIRE(moved.course_phase_m);
    CHECK(*moved.course_phase_m == Approx(-off).margin(0.003));
    CHECK(moved.area_m2 == Approx(truth).epsilon(0.04));
  }

  // The conduit over intact courses (course 3's top) while the brick of course 1 goes: nothing to complete.
  after.boxes = {{Eigen::Vector3d(-0.05, 0.20, 1.0), Eigen::Vector3d(0.05, 0.25, 1.04)}};
  before.rails = after.rails = {{0.09, 0.98, 0.016}};
  in.before = before.cloud(Pose::Identity(), 1);
  in.after = after.cloud(Pose::Identity(), 2);
  for (const double off : {0.0, -0.009, 0.009}) {
    Courses shifted = fiveCmCourses();
    shifted.foot += off;
    const auto apart = ChangeDetector().run(in, shifted);
    INFO("foot off by " << off * 1e3 << " mm: " << apart.area_m2 * 1e4 << " cm^2");
    CHECK(apart.occlusion_fill_m2 == 0.0);
    CHECK(apart.area_m2 == Approx(truth).epsilon(0.04));
  }

  // Degenerate courses are an error, not a silent fill.
  const Courses along_normal{Eigen::Vector3d(0, 0, 1), 0.0, 0.05}, flat{Eigen::Vector3d(0, -1, 0), 0.0, 0.0};
  CHECK_THROWS_WITH(ChangeDetector().run(in, along_normal), Catch::Contains("up direction"));
  CHECK_THROWS_WITH(ChangeDetector().run(in, flat), Catch::Contains("course height"));
  const Courses nowhere{Eigen::Vector3d(0, -1, 0), std::nan(""), 0.05};
  CHECK_THROWS_WITH(ChangeDetector().run(in, nowhere), Catch::Contains("foot"));
  // The completion's own parameters are checked where the detector is made.
  for (double strip : {0.0, -0.005, std::nan("")}) {
    DiffParams bad;
    bad.completion_strip_m = strip;
    CHECK_THROWS_WITH(ChangeDetector{bad}, Catch::Contains("completion_strip_m"));
  }
  for (double visible : {0.0, 1.5, std::nan("")}) {
    DiffParams bad;
    bad.completion_min_visible = visible;
    CHECK_THROWS_WITH(ChangeDetector{bad}, Catch::Contains("completion_min_visible"));
  }
}

TEST_CASE("unorganized clouds (z-buffered) give the organized result within 5 %", "[change][unorganized]") {
  SyntheticWall before, after;
  after.boxes = {brick(-0.03, -0.02)};
  auto b = before.cloud(Pose::Identity(), 1), a = after.cloud(Pose::Identity(), 2);
  auto shuffle = [](const pcl::PointCloud<pcl::PointXYZ>::Ptr& c) {
    auto out = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    for (const auto& p : *c)
      if (std::isfinite(p.z)) out->push_back(p);
    std::mt19937 rng(7);
    std::shuffle(out->begin(), out->end(), rng);
    out->width = static_cast<std::uint32_t>(out->size());
    out->height = 1;
    return out;
  };
  DiffInput<pcl::PointXYZ> in{shuffle(b), shuffle(a), Pose::Identity(), before.plane()};
  const auto r = ChangeDetector().run(in);
  INFO("area " << r.area_m2 * 1e4 << " cm^2");
  // 5 %: the z-buffer's pixel is 1/0.7 of the mean point spacing, so its rim is a little coarser.
  CHECK(r.area_m2 == Approx(0.07 * 0.045).epsilon(0.05));
}

TEST_CASE("a brick pocket's volume: concave and 2.5D within 10 %, convex at or near the truth", "[change][volume]") {
  SyntheticWall before, after;
  after.boxes = {brick(-0.03, -0.02)};
  const double truth = after.boxes[0].volume();
  const auto r = diffPair(before, after, Pose::Identity(), Pose::Identity());
  INFO("truth " << truth * 1e6 << " cm^3; convex " << r.volume_convex_m3 * 1e6 << " concave " << r.volume_concave_m3 * 1e6
                << " 2.5D " << r.volume_25d_m3 * 1e6 << " alpha " << r.regions[0].alpha_m2);
  REQUIRE(r.regions.size() == 1);
  // The box is convex, so the hull of noise-free samples of its surfaces is the box. Measured: -5 %, from
  // the rim (the last pixel row inside each edge is up to 1.7 mm in, 2 % on the 4.5 cm side) and the
  // denoising fit, which rounds the floor's corners; hence 0.90 from below.
  CHECK(r.volume_convex_m3 >= 0.90 * truth);
  CHECK(r.volume_convex_m3 <= 1.05 * truth);
  CHECK(r.volume_concave_m3 == Approx(truth).epsilon(0.10));
  CHECK(r.volume_25d_m3 == Approx(truth).epsilon(0.10));
  CHECK(r.changed_voxels > 0);
  CHECK(r.xor_points.size() == r.regions[0].hull_points);
}

TEST_CASE("a spherical-cap crater: every method within 10 % of pi h^2 (3R - h) / 3", "[change][volume]") {
  SyntheticWall before, after;
  const double R = 0.08, h = 0.04;  // a bowl 4 cm deep, 12.6 cm across the rim
  after.balls = {{Eigen::Vector3d(0.0, 0.0, 1.0 + h - R), R}};
  const double truth = test::capVolume(R, h);
  const auto r = diffPair(before, after, Pose::Identity(), Pose::Identity());
  INFO("truth " << truth * 1e6 << " cm^3; convex " << r.volume_convex_m3 * 1e6 << " concave " << r.volume_concave_m3 * 1e6
                << " 2.5D " << r.volume_25d_m3 * 1e6 << " area " << r.area_m2 * 1e4);
  REQUIRE(r.regions.size() == 1);
  // Area: the superficial diff sees the bowl where it is deeper than the see-through tolerance
  // max(voxel/2, 3 sqrt(2) sigma(1 m)) = 6.0 mm; the shallow ring outside cannot be told from noise.
  const double tol = std::max(0.005, 3 * std::sqrt(2.0) * 1.425e-3);
  const double seen_r2 = R * R - (R - h + tol) * (R - h + tol);
  CHECK(r.area_m2 == Approx(M_PI * seen_r2).epsilon(0.05));
  CHECK(r.volume_convex_m3 == Approx(truth).epsilon(0.10));
  CHECK(r.volume_concave_m3 == Approx(truth).epsilon(0.10));
  CHECK(r.volume_25d_m3 == Approx(truth).epsilon(0.10));
}

TEST_CASE("an L-shaped excavation: the concave hull beats the convex hull", "[change][volume]") {
  SyntheticWall before, after;
  // Three bricks in an L (two side by side, one below the left one): the convex hull fills the notch.
  after.boxes = {brick(-0.07, -0.045), brick(0.0, -0.045), brick(-0.07, 0.0)};
  const double truth = 3 * 0.07 * 0.045 * 0.035;
  const auto r = diffPair(before, after, Pose::Identity(), Pose::Identity());
  INFO("truth " << truth * 1e6 << " cm^3; convex " << r.volume_convex_m3 * 1e6 << " concave " << r.volume_concave_m3 * 1e6
                << " 2.5D " << r.volume_25d_m3 * 1e6);
  REQUIRE(r.regions.size() == 1);
  CHECK(r.area_m2 == Approx(3 * 0.07 * 0.045).epsilon(0.03));
  // The notch is a brick's worth; the hull fills its diagonal half: 3.5 bricks for 3 (+17 %).
  CHECK(r.volume_convex_m3 >= 1.1 * truth);
  CHECK(r.volume_concave_m3 == Approx(truth).epsilon(0.10));
  CHECK(std::abs(r.volume_concave_m3 - truth) < std::abs(r.volume_convex_m3 - truth));
}

TEST_CASE("the diff is deterministic", "[change][determinism]") {
  SyntheticWall before, after;
  after.boxes = {brick(-0.03, -0.02), brick(0.1, 0.1)};
  const auto a = diffPair(before, after, Pose::Identity(), Pose::Identity());
  const auto b = diffPair(before, after, Pose::Identity(), Pose::Identity());
  CHECK(a.area_m2 == b.area_m2);
  // CGAL builds hull faces in an order that follows memory addresses, so the volumes' last bits may differ
  // between runs in one process; everything of ours is bit-identical.
  CHECK(a.volume_convex_m3 == Approx(b.volume_convex_m3).epsilon(1e-12));
  CHECK(a.volume_concave_m3 == Approx(b.volume_concave_m3).epsilon(1e-12));
  CHECK(a.volume_25d_m3 == b.volume_25d_m3);
  CHECK(a.changed_voxels == b.changed_voxels);
  CHECK(a.xor_points == b.xor_points);
}

TEST_CASE("bad input is a clear error", "[change][errors]") {
  SyntheticWall wall;
  auto cloud = wall.cloud(Pose::Identity(), 1);
  auto empty = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  auto nan_only = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(4, 1);
  for (auto& p : *nan_only) p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
  DiffInput<pcl::PointXYZ> in{cloud, empty, Pose::Identity(), wall.plane()};
  CHECK_THROWS_AS(ChangeDetector().run(in), DataError);
  CHECK_THROWS_WITH(ChangeDetector().run(in), Catch::Contains("after cloud") && Catch::Contains("empty"));
  in.after = nan_only;
  CHECK_THROWS_WITH(ChangeDetector().run(in), Catch::Contains("empty"));
  in.after = nullptr;
  CHECK_THROWS_WITH(ChangeDetector().run(in), Catch::Contains("null"));
  for (double v : {0.0, -0.01}) {
    DiffParams p;
    p.voxel_m = v;
    CHECK_THROWS_AS(ChangeDetector(p), ParameterError);
    CHECK_THROWS_WITH(ChangeDetector(p), Catch::Contains("voxel_m") && Catch::Contains("> 0"));
  }
  for (double a : {0.0, -1e-4}) {
    DiffParams p;
    p.alpha_m2 = a;
    CHECK_THROWS_WITH(ChangeDetector(p), Catch::Contains("alpha_m2") && Catch::Contains("> 0"));
  }
  for (double e : {-0.1, 1.0}) {
    DiffParams p;
    p.edge_dropout = e;
    CHECK_THROWS_WITH(ChangeDetector(p), Catch::Contains("edge_dropout") && Catch::Contains("[0, 1)"));
  }
  CHECK_THROWS_AS(parseHullMode("cubic", "--hull"), ParameterError);
  CHECK(parseHullMode("concave", "--hull") == HullMode::Concave);
}

// Re-levelling (docs/change.md): a registration error along the view moves the whole after surface, and a
// wide shallow crater's volume is its area times its mean depth, so 1.5 mm is ~25 % of this 1.2 cm bowl.
// The intact wall around it must read a zero height difference; the ring fit measures the error there.
TEST_CASE("re-levelling on the intact wall cancels a relative pose error along the view", "[change][volume][relevel]") {
  SyntheticWall before, after;
  const double a = 0.10, h = 0.012, R = (a * a + h * h) / (2 * h);  // a bowl 20 cm across, 1.2 cm deep
  after.balls = {{Eigen::Vector3d(0.0, 0.0, 1.0 + h - R), R}};
  const double truth = test::capVolume(R, h);
  // The transform the diff is given: the true one, then 1.5 mm deeper along the camera axis and tilted by
  // 0.05 degrees about the camera's y axis (what the propagator's relative poses are off by, or less).
  Pose err = Pose::Identity();
  err.translation() = Eigen::Vector3d(0, 0, 0.0015);
  err.linear() = Eigen::AngleAxisd(0.05 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  DiffInput<pcl::PointXYZ> in;
  in.before = before.cloud(Pose::Identity(), 1);
  in.after = after.cloud(Pose::Identity(), 2);
  in.plane = before.plane();
  DiffParams hulls_off;
  hulls_off.hull = HullMode::None;
  DiffParams raw = hulls_off;
  raw.relevel = false;
  const auto exact = ChangeDetector(hulls_off).run(in);
  in.T_before_after = err;
  const auto levelled = ChangeDetector(hulls_off).run(in);
  const auto unlevelled = ChangeDetector(raw).run(in);
  INFO("truth " << truth * 1e6 << " cm^3; true pose " << exact.volume_25d_m3 * 1e6 << ", pose error re-levelled "
                << levelled.volume_25d_m3 * 1e6 << ", not re-levelled " << unlevelled.volume_25d_m3 * 1e6);
  REQUIRE(levelled.regions.size() == 1);
  const auto& g = levelled.regions[0];
  INFO("relevel " << toString(g.relevel) << " cells " << g.relevel_cells << " offset " << g.relevel_offset_m * 1e3
                  << " mm tilt " << g.relevel_tilt << " rms " << g.relevel_rms_m * 1e3 << " mm");
  // The ring surrounds the bowl: offset and tilt. The offset at the bowl's centre is the 1.5 mm along the
  // view (the 0.05 degree tilt adds nothing at the centre, which is on the axis), to within a quarter of a
  // millimetre (several hundred cells of ~0.5 mm noise each: the fit's own error is ~0.05 mm).
  CHECK(g.relevel == Relevel::Plane);
  CHECK(g.relevel_offset_m == Approx(0.0015).margin(0.00025));
  CHECK(g.relevel_tilt == Approx(std::tan(0.05 * M_PI / 180.0)).margin(3e-4));
  // Without it the error is that of a 1.5 mm thick disc over the measured footprint (~20 %).
  CHECK(std::abs(unlevelled.volume_25d_m3 - truth) > 0.15 * truth);
  // With it, the volume is the true-pose one to within 3 % of the truth (what is left of the fit's error
  // times the footprint, and the margin growth's response to it), and within 10 % of the truth, as the
  // spherical cap with the true poses is.
  CHECK(std::abs(levelled.volume_25d_m3 - exact.volume_25d_m3) <= 0.03 * truth);
  CHECK(levelled.volume_25d_m3 == Approx(truth).epsilon(0.10));
  CHECK(exact.volume_25d_m3 == Approx(truth).epsilon(0.10));
  // The re-levelled back sheet feeds the hulls too: the concave volume moves toward the true-pose one.
  // (Measured: true pose 199, re-levelled 219, not re-levelled larger still; the alpha complex over the
  // moved sheet is not the same complex, so it follows less closely than the 2.5D volume: docs/change.md.)
  const auto hl = ChangeDetector().run(in);
  DiffParams raw_hulls;
  raw_hulls.relevel = false;
  const auto hu = ChangeDetector(raw_hulls).run(in);
  in.T_before_after = Pose::Identity();
  const auto hx = ChangeDetector().run(in);
  INFO("concave: true pose " << hx.volume_concave_m3 * 1e6 << ", pose error re-levelled " << hl.volume_concave_m3 * 1e6
                             << ", not re-levelled " << hu.volume_concave_m3 * 1e6);
  CHECK(std::abs(hl.volume_concave_m3 - hx.volume_concave_m3) < 0.5 * std::abs(hu.volume_concave_m3 - hx.volume_concave_m3));
  CHECK(hl.volume_concave_m3 == Approx(truth).epsilon(0.20));
}

TEST_CASE("a region whose intact ring is too small is not re-levelled, and says so", "[change][volume][relevel]") {
  SyntheticWall before, after;
  after.boxes.push_back(brick(-0.035, -0.0225));
  DiffInput<pcl::PointXYZ> in{before.cloud(Pose::Identity(), 1), after.cloud(Pose::Identity(), 2), Pose::Identity(),
                              before.plane()};
  DiffParams need_more, off;
  need_more.hull = off.hull = HullMode::None;
  need_more.min_relevel_cells = 1000000;  // more cells than the ring can have
  off.relevel = false;
  const auto r = ChangeDetector(need_more).run(in);
  const auto o = ChangeDetector(off).run(in);
  REQUIRE(r.regions.size() == 1);
  REQUIRE(o.regions.size() == 1);
  CHECK(r.regions[0].relevel == Relevel::TooSmall);
  CHECK(r.regions[0].relevel_cells > 0);  // the ring it did find
  CHECK(o.regions[0].relevel == Relevel::Off);
  CHECK(r.volume_25d_m3 == o.volume_25d_m3);  // nothing applied
  CHECK_THROWS_AS(ChangeDetector([] { DiffParams p; p.min_relevel_cells = 2; return p; }()), ParameterError);
  CHECK_THROWS_AS(ChangeDetector([] { DiffParams p; p.relevel_ring_cells = 0; return p; }()), ParameterError);
}
