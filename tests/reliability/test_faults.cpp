// The propagator under injected faults (issue 11, item 3; docs/reliability.md), against the simulator's exact
// ground truth on data/mockup30. Every fault runs over frames 10-12 (or 10-13) of the odom-refined variant;
// each test checks the three promises of docs/segmentation.md ("Status and failures"):
//  - detection: a frame within one frame of the fault's start is Lost or Degraded;
//  - safety: no Ok/Feedback frame anywhere has a plane more than 1 deg or 1 cm from the truth;
//  - recovery: from 5 frames after the fault's end on, every frame is Ok/Feedback with a good plane.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>

#include "demoseg/core/error.hpp"
#include "reliability_support.hpp"

using namespace demoseg;
using sim::Fault;

namespace {

std::string mockup30() { return std::string(DEMOSEG_SOURCE_DIR) + "/data/mockup30"; }

const io::Dataset& dataset() {
  static const io::Dataset ds = io::Dataset::open(mockup30());
  return ds;
}

// A turn about the base's vertical axis (world y), as the camera sees it after frame k's odometry.
Pose yawStep(double deg, std::size_t k) {
  const Eigen::Vector3d up = dataset().odometry(k).linear().transpose() * Eigen::Vector3d::UnitY();
  Pose p = Pose::Identity();
  p.linear() = Eigen::AngleAxisd(deg * M_PI / 180, up).toRotationMatrix();
  return p;
}
Pose shift(double x, double y, double z) {
  Pose p = Pose::Identity();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

std::string describe(const test::Outcome& o) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "frame %zu %s%s: %.3f deg, %.2f mm, pose %.1f mm (%s)", o.k, toString(o.status),
                o.faulted ? " [fault]" : "", o.angle_deg, o.offset_m * 1000, o.pose_err_m * 1000, o.message.c_str());
  return buf;
}

// The safety promise: a plane reported as good is within 1 deg and 1 cm of the truth.
void requireNoWrongPlane(const std::vector<test::Outcome>& out) {
  for (const auto& o : out) {
    INFO(describe(o));
    if (!o.flagged()) REQUIRE(o.planeGood());
  }
}
bool detected(const std::vector<test::Outcome>& out, std::size_t first) {
  for (const auto& o : out)
    if ((o.k == first || o.k == first + 1) && o.flagged()) return true;
  return false;
}
void requireRecovered(const std::vector<test::Outcome>& out, std::size_t last) {
  REQUIRE(out.size() > last + 6);
  for (const auto& o : out) {
    if (o.k < last + 5) continue;
    INFO(describe(o));
    REQUIRE_FALSE(o.flagged());
    REQUIRE(o.planeGood());
    // The pose too: a plane that is right while the pose slid along the wall draws every obstacle of the
    // world model in the wrong place. 1 cm, as for the plane (clean frames: at most 2.4 mm on mockup30).
    REQUIRE(o.pose_err_m <= 0.01);
  }
}
// All three promises, for a fault over [first, last].
void requireHandled(const std::vector<Fault>& faults, std::size_t first, std::size_t last) {
  const auto out = test::runFaults(dataset(), faults, last + 10);
  for (const auto& o : out) UNSCOPED_INFO(describe(o));
  REQUIRE(detected(out, first));
  requireNoWrongPlane(out);
  requireRecovered(out, last);
}

}  // namespace

TEST_CASE("the fault layer does what it says", "[reliability][faults]") {
  const io::Dataset& ds = dataset();
  const sim::SequenceFrame clean = sim::loadFrame(ds, 5);
  SECTION("a burst blanks the asked fraction of the image, in patches, and nothing else") {
    sim::FaultInjector inj(ds.camera(), {Fault::depthBurst(5, 5, 0.3)});
    for (std::size_t k = 0; k < 5; ++k) inj.next(sim::loadFrame(ds, k));
    const sim::SequenceFrame f = inj.next(sim::loadFrame(ds, 5));
    REQUIRE(f.dropped_fraction == Approx(0.3).margin(0.005));
    std::size_t changed = 0, blanked_readings = 0;
    for (std::size_t i = 0; i < f.depth.data.size(); ++i) {
      if (f.depth.data[i] != clean.depth.data[i]) {
        ++changed;
        REQUIRE(f.depth.data[i] == 0);  // a burst only removes readings
      }
      blanked_readings += clean.depth.data[i] && !f.depth.data[i];
    }
    REQUIRE(changed == blanked_readings);
    REQUIRE(changed > 0.25 * f.depth.data.size());  // most of the blanked pixels had a reading
  }
  SECTION("frozen odometry stays put while the truth moves, and the missed motion stays missed") {
    sim::FaultInjector inj(ds.camera(), {Fault::frozenOdometry(3, 5)});
    std::vector<sim::SequenceFrame> fr;
    for (std::size_t k = 0; k < 8; ++k) fr.push_back(inj.next(sim::loadFrame(ds, k)));
    for (std::size_t k = 3; k <= 5; ++k) REQUIRE((fr[k].odometry.matrix() - fr[2].odometry.matrix()).norm() < 1e-12);
    REQUIRE((fr[5].truth.translation() - fr[2].truth.translation()).norm() > 0.02);  // the base did move
    // After the freeze the increments are the clean ones again.
    const Pose inc_clean = ds.odometry(6).inverse() * ds.odometry(7), inc = fr[6].odometry.inverse() * fr[7].odometry;
    REQUIRE((inc_clean.matrix() - inc.matrix()).norm() < 1e-9);
  }
  SECTION("a shaken camera sees the same world from its turned pose") {
    // Without blur the turned view's points, mapped by its (new) true pose, land where the clean ones do:
    // on the true wall plane for wall pixels.
    sim::FaultInjector inj(ds.camera(), {Fault::cameraShake(5, 5, 1.5, 0.0)});
    for (std::size_t k = 0; k < 5; ++k) inj.next(sim::loadFrame(ds, k));
    const sim::SequenceFrame f = inj.next(sim::loadFrame(ds, 5));
    REQUIRE(Eigen::AngleAxisd(clean.truth.linear().transpose() * f.truth.linear()).angle() * 180 / M_PI ==
            Approx(1.5).margin(1e-9));
    // Brick side faces inside holes are wall too (up to 3.5 cm behind the face): compare the share of wall
    // pixels on the true plane with the clean frame's.
    const CameraIntrinsics& c = ds.camera();
    auto onPlane = [&](const sim::SequenceFrame& fr) {
      const Plane wall = ds.scene()->plane->transformed(fr.truth.inverse());
      std::size_t n = 0, on = 0;
      for (int v = 0; v < c.height; v += 2)
        for (int u = 0; u < c.width; u += 2) {
          if (fr.labels.at(u, v) != kWall || !fr.depth.at(u, v)) continue;
          const double z = fr.depth.at(u, v) / c.depth_scale;
          const Eigen::Vector3d p(z * (u - c.cx) / c.fx, z * (v - c.cy) / c.fy, z);
          ++n;
          // Noise (sigma(0.85 m) = 1 mm, quantization 1.7 mm) plus half a pixel of resampling on the wall.
          on += std::abs(wall.signedDistance(p)) < 0.006;
        }
      REQUIRE(n > 10000);
      return static_cast<double>(on) / static_cast<double>(n);
    };
    const double clean_share = onPlane(clean), shaken_share = onPlane(f);
    INFO("on the true plane: clean " << clean_share << ", shaken " << shaken_share);
    REQUIRE(clean_share > 0.9);
    REQUIRE(shaken_share > clean_share - 0.01);
  }
  SECTION("the person's legs are in front of the wall, where they are drawn") {
    sim::FaultInjector inj(ds.camera(), {Fault::person(5, 5)});
    for (std::size_t k = 0; k < 5; ++k) inj.next(sim::loadFrame(ds, k));
    const sim::SequenceFrame f = inj.next(sim::loadFrame(ds, 5));
    REQUIRE(f.occluded_fraction > 0.1);
    std::size_t closer = 0, farther = 0;
    for (std::size_t i = 0; i < f.depth.data.size(); ++i) {
      if (f.depth.data[i] == clean.depth.data[i] || !f.depth.data[i] || !clean.depth.data[i]) continue;
      (f.depth.data[i] < clean.depth.data[i] ? closer : farther) += 1;
    }
    REQUIRE(closer > 10000);
    REQUIRE(farther == 0);  // a person only hides things
  }
}

TEST_CASE("depth dropout bursts of 10, 30 and 50 % of the frame are reported and leave the plane right",
          "[reliability][faults]") {
  const double fraction = GENERATE(0.1, 0.3, 0.5);
  INFO("burst " << fraction);
  const auto out = test::runFaults(dataset(), {Fault::depthBurst(10, 12, fraction)}, 22);
  for (const auto& o : out) UNSCOPED_INFO(describe(o));
  for (std::size_t k = 10; k <= 12; ++k) REQUIRE(out[k].status == FrameStatus::Degraded);
  requireNoWrongPlane(out);
  requireRecovered(out, 12);
}

TEST_CASE("whole frames missing are lost, and the next frame recovers", "[reliability][faults]") {
  const auto out = test::runFaults(dataset(), {Fault::missingFrames(10, 11)}, 21);
  REQUIRE(out[10].status == FrameStatus::Lost);
  REQUIRE(out[11].status == FrameStatus::Lost);
  requireNoWrongPlane(out);
  INFO(describe(out[12]));
  REQUIRE_FALSE(out[12].flagged());
  requireRecovered(out, 11);
}

TEST_CASE("odometry jumps of 10 cm toward the wall and of 5 deg are reported, and cost one frame",
          "[reliability][faults]") {
  SECTION("10 cm toward the wall") { requireHandled({Fault::odometryJump(10, shift(0, 0, 0.10))}, 10, 10); }
  SECTION("5 deg of heading") { requireHandled({Fault::odometryJump(10, yawStep(5, 9))}, 10, 10); }
}

TEST_CASE("odometry faults along the wall are reported, re-localised on the foreground, and cost one frame",
          "[reliability][faults]") {
  // Along a planar wall the registration sees a slide only through the tubes, holes and edges within its
  // association gate; the propagator's in-plane search (docs/segmentation.md, "Status and failures") puts
  // the foreground back on the reference's and flags the frame.
  SECTION("a 10 cm jump along the wall") { requireHandled({Fault::odometryJump(10, shift(0.10, 0, 0))}, 10, 10); }
  SECTION("a 10 cm jump up (along the wall too)") {
    requireHandled({Fault::odometryJump(10, shift(0, -0.10, 0))}, 10, 10);
  }
  SECTION("frozen odometry for 4 frames while the base moves") {
    requireHandled({Fault::frozenOdometry(10, 13)}, 10, 13);
  }
  SECTION("wheel slip: twice the motion and 1 deg of heading per move, 3 moves") {
    requireHandled({Fault::wheelSlip(10, 12, 2.0, 1.0)}, 10, 12);
  }
}

TEST_CASE("a slid pose is corrected to within a centimetre in the frame that shows it", "[reliability][faults]") {
  // The re-localisation itself, not only the flag: each faulty frame that reports a slide ends within 1 cm
  // of the true pose (the search's finest step is 2 mm; the rest is the registration's own error).
  for (const auto& faults : {std::vector<Fault>{Fault::odometryJump(10, shift(0.10, 0, 0))},
                             std::vector<Fault>{Fault::frozenOdometry(10, 13)}}) {
    const auto out = test::runFaults(dataset(), faults, 16);
    std::size_t slid = 0;
    for (const auto& o : out) {
      INFO(describe(o));
      if (o.slide_m > 0) {
        ++slid;
        CHECK(o.status == FrameStatus::Degraded);
        CHECK(o.pose_err_m <= 0.01);
      }
    }
    CHECK(slid >= 1);
  }
}

TEST_CASE("a person in front of the wall is not mistaken for a slide", "[reliability][faults]") {
  // The person is foreground no shift explains; sliding it onto pixels the reference never saw must not
  // count as explaining it (it did before that rule: a 29 cm false slide).
  const auto out = test::runFaults(dataset(), {Fault::person(10, 13)}, 16);
  for (const auto& o : out) {
    INFO(describe(o));
    CHECK(o.slide_m == 0.0);
  }
}

TEST_CASE("a camera shaken after a relocation, with blur within the frame, is reported and recovers",
          "[reliability][faults]") {
  // The mount swings 1.5 deg at the first snapshot after the move, halving with alternating sign at each
  // later one; within a frame the camera turns by 0.3 deg (scaled alike) from the top row to the bottom.
  requireHandled({Fault::cameraShake(10, 12, 1.5, 0.3)}, 10, 12);
}

TEST_CASE("a person walking between the robot and the wall is reported and leaves the plane right",
          "[reliability][faults]") {
  requireHandled({Fault::person(10, 13)}, 10, 13);
}

TEST_CASE("explore faults", "[.explore]") {
  // Prints every fault's frames (docs/reliability.md's figures): demoseg_reliability_tests "[.explore]"
  const io::Dataset& ds = dataset();
  auto print = [](const std::string& title, const std::vector<test::Outcome>& out) {
    std::printf("== %s\n", title.c_str());
    for (const auto& o : out)
      std::printf("%2zu %-8s %s %6.3f deg %6.2f mm pose %6.1f mm | drop %.2f occl %.2f | sigma %5.2f blind %.3f front %.3f slide %5.1f mm\n",
                  o.k, toString(o.status), o.faulted ? "F" : " ", o.angle_deg, o.offset_m * 1000, o.pose_err_m * 1000,
                  o.dropped, o.occluded, o.odometry_sigmas, o.blind, o.in_front, o.slide_m * 1000);
  };
  const std::size_t n = 20;
  print("none", test::runFaults(ds, {}, 30));
  for (double fr : {0.1, 0.3, 0.5}) print("burst " + std::to_string(fr), test::runFaults(ds, {Fault::depthBurst(10, 12, fr)}, n));
  print("missing", test::runFaults(ds, {Fault::missingFrames(10, 11)}, n));
  print("jump x 10cm", test::runFaults(ds, {Fault::odometryJump(10, shift(0.10, 0, 0))}, n));
  print("jump y 10cm", test::runFaults(ds, {Fault::odometryJump(10, shift(0, -0.10, 0))}, n));
  print("jump z 10cm", test::runFaults(ds, {Fault::odometryJump(10, shift(0, 0, 0.10))}, n));
  print("jump yaw 5", test::runFaults(ds, {Fault::odometryJump(10, yawStep(5, 9))}, n));
  print("frozen", test::runFaults(ds, {Fault::frozenOdometry(10, 13)}, n));
  print("slip", test::runFaults(ds, {Fault::wheelSlip(10, 12, 2.0, 1.0)}, n));
  print("shake", test::runFaults(ds, {Fault::cameraShake(10, 12, 1.5, 0.3)}, n));
  print("person", test::runFaults(ds, {Fault::person(10, 13)}, n));
}

TEST_CASE("the slide search's parameters are checked", "[reliability][faults]") {
  PropagatorParams p = variantParams("odom-refined");
  p.max_slide_m = -0.1;
  REQUIRE_THROWS_WITH(Propagator(p), Catch::Contains("max_slide_m must be finite and >= 0"));
  p.max_slide_m = 0.02;  // less than two steps of the coarse grid: no bracketed minimum is possible
  REQUIRE_THROWS_WITH(Propagator(p), Catch::Contains("max_slide_m >= 0.04"));
  p.max_slide_m = 0.2;
  p.slide_explained = 0;
  REQUIRE_THROWS_AS(Propagator(p), ParameterError);
  p.slide_explained = 0.3;
  p.max_slide_m = 0;  // disabled: the other fields do not matter
  p.slide_margin_m = -1;
  REQUIRE_NOTHROW(Propagator(p));
  // Disabled, the along-wall jump goes back to being unseen: the search is what detects it.
  const auto out = test::runFaults(dataset(), {Fault::odometryJump(10, shift(0.10, 0, 0))}, 12, "odom-refined", 0.0);
  CHECK_FALSE(detected(out, 10));
  CHECK(out[11].pose_err_m > 0.05);
}
