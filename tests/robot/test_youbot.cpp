// youBot model (issue 7, item 1): the URDF's geometry, FK against hand-derived poses, FK(IK(x)) = x over the
// reachable workspace, IK solutions within the limits, the reachable set against brute-force joint sampling,
// the Kinect mount against the simulator's, and the capsule distances against dense sampling.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "demoseg/core/error.hpp"
#include "demoseg/robot/collision.hpp"
#include "demoseg/robot/youbot.hpp"
#include "demoseg/sim/scenario.hpp"

using namespace demoseg;
using namespace demoseg::robot;
using urdf::deg;

namespace {
JointVector randomJoints(std::mt19937_64& g, const JointLimits& l) {
  JointVector q;
  for (int i = 0; i < kArmJoints; ++i) q[i] = std::uniform_real_distribution<double>(l.lower[i], l.upper[i])(g);
  return q;
}
double angleDiff(double a, double b) { return std::abs(std::remainder(a - b, 2 * urdf::kPi)); }
}  // namespace

TEST_CASE("candle pose: tool straight up above joint 1's axis at the URDF's summed heights", "[robot]") {
  const YoubotModel m;
  const ArmFk fk = m.forward(candlePose());
  // Heights above the floor: base_link 0.084, then 0.046 + 0.096 + 0.019 + 0.155 + 0.135 + 0.130 + tool.
  const double h = 0.084 + 0.046 + 0.096 + 0.019 + 0.155 + 0.135 + 0.130 + m.params().tool.length_m;
  // Forward: arm_link_0 0.143 + joint 1 0.024 + shoulder 0.033 + joint 5's -0.002 (x of arm_link_4 = forward),
  // and the pusher's bracket along arm_link_5's x, also forward at roll 0.
  CHECK(fk.tip().x() == Approx(0.0).margin(1e-12));
  CHECK(fk.tip().y() == Approx(-h).margin(1e-12));
  CHECK(fk.tip().z() == Approx(0.143 + 0.024 + 0.033 - 0.002 + m.params().tool.offset_m).margin(1e-12));
  CHECK((fk.approach() - Eigen::Vector3d(0, -1, 0)).norm() < 1e-12);
  // Joint 2 (arm_link_2's origin) 0.245 m above the floor, 0.2 m ahead of the base centre.
  CHECK((fk.links[2].translation() - Eigen::Vector3d(0, -0.245, 0.2)).norm() < 1e-12);
  // q1 down by 90 deg turns the arm plane to heading +90 deg: to the left (base_link +y, base -x).
  JointVector q = candlePose();
  q[0] -= deg(90);  // heading +90 deg = left in base_link (y left) = base -x
  q[1] += deg(90);  // lower arm horizontal, pointing along the heading
  const ArmFk side = m.forward(q);
  CHECK(side.links[3].translation().x() == Approx(-(0.033 + 0.155)).margin(1e-12));
  CHECK(side.links[3].translation().y() == Approx(-0.245).margin(1e-12));
}

TEST_CASE("zero pose and limits are the URDF's", "[robot]") {
  const JointLimits l = urdfJointLimits();
  CHECK(l.upper[0] == Approx(deg(338)));
  CHECK(l.upper[1] == Approx(deg(155)));
  CHECK(l.lower[2] == Approx(deg(-297)));
  CHECK(l.upper[3] == Approx(deg(205)));
  CHECK(l.upper[4] == Approx(deg(335)));
  CHECK(l.contains(JointVector::Zero()));
  CHECK(l.contains(candlePose()));
  const JointVector a = planarAngles(JointVector::Zero());
  // Folded rest: heading 170 deg, lower arm tilted 65 deg backward.
  CHECK(a[0] == Approx(deg(170)));
  CHECK(a[1] == Approx(deg(-65)));
}

TEST_CASE("FK(IK(x)) = x within 0.1 mm over the reachable workspace, every solution within the limits", "[robot]") {
  const YoubotModel m;
  const JointLimits l = m.params().limits;
  std::mt19937_64 g(7);
  double max_pos = 0, max_dir = 0;
  int n = 0, solutions = 0, missed_own = 0;
  for (int it = 0; it < 20000; ++it) {
    const JointVector q = randomJoints(g, l);
    const ArmFk fk = m.forward(q);
    const double roll = planarAngles(q)[4];
    const IkResult r = m.inverse(fk.tip(), fk.approach(), roll);
    REQUIRE(r.in_plane);
    REQUIRE(!r.solutions.empty());
    ++n;
    bool own = false;
    for (const auto& s : r.solutions) {
      ++solutions;
      REQUIRE(l.contains(s.q));
      const ArmFk f2 = m.forward(s.q);
      max_pos = std::max(max_pos, (f2.tip() - fk.tip()).norm());
      max_dir = std::max(max_dir, (f2.approach() - fk.approach()).norm());
      double dq = 0;
      for (int i = 0; i < kArmJoints; ++i) dq = std::max(dq, angleDiff(s.q[i], q[i]));
      if (dq < 1e-6) own = true;
    }
    if (!own) ++missed_own;
  }
  std::printf("IK: %d configurations, %.2f solutions each, max tip error %.3g m, max approach error %.3g, "
              "own configuration not among the solutions: %d\n",
              n, double(solutions) / n, max_pos, max_dir, missed_own);
  CHECK(max_pos < 1e-4);
  CHECK(max_dir < 1e-6);
  // The sampled configuration itself is one of the (at most 4) solutions, except at the straight-elbow
  // singularity where two branches coincide (measure zero).
  CHECK(missed_own == 0);
}

TEST_CASE("an offset pusher: FK(IK(x)) = x at any roll, its rod offset_m below the wrist in a horizontal push", "[robot]") {
  YoubotParams p, s0;
  p.tool.offset_m = 0.09;
  s0.tool.offset_m = 0.0;
  const YoubotModel m(p), straight(s0);
  const JointLimits l = m.params().limits;
  std::mt19937_64 g(11);
  double max_pos = 0, max_dir = 0;
  int n = 0;
  for (int it = 0; it < 5000; ++it) {
    JointVector q = randomJoints(g, l);
    if (it % 2 == 0) q[4] = urdf::kJ5Yaw;  // roll 0 (the loop's): the bracket in the arm's plane
    const ArmFk fk = m.forward(q);
    // The tip is the straight tool's tip moved offset_m along arm_link_5's x, i.e. across the approach.
    const Eigen::Vector3d along_x = fk.links[5].linear().col(0);
    CHECK((fk.tip() - straight.forward(q).tip() - 0.09 * along_x).norm() < 1e-12);
    const IkResult r = m.inverse(fk.tip(), fk.approach(), planarAngles(q)[4]);
    REQUIRE(r.in_plane);
    REQUIRE(!r.solutions.empty());
    ++n;
    for (const auto& s : r.solutions) {
      REQUIRE(l.contains(s.q));
      const ArmFk f2 = m.forward(s.q);
      max_pos = std::max(max_pos, (f2.tip() - fk.tip()).norm());
      max_dir = std::max(max_dir, (f2.approach() - fk.approach()).norm());
    }
  }
  CHECK(n == 5000);
  CHECK(max_pos < 1e-4);
  CHECK(max_dir < 1e-6);
  // A horizontal push straight ahead: the bracket hangs down, so the wrist (arm_link_5's origin) is
  // offset_m above the tip.
  const Eigen::Vector3d tip(0.0, -0.20, 0.60), ahead(0, 0, 1);  // base frame: y is down
  const IkResult r = m.inverse(tip, ahead, 0.0);
  REQUIRE(!r.solutions.empty());
  for (const auto& s : r.solutions) {
    const ArmFk f = m.forward(s.q);
    CHECK(f.links[5].translation().y() == Approx(tip.y() - 0.09).margin(1e-9));
  }
  // Any other roll turns the bracket out of the arm's plane, which then passes beside the tip: the approach
  // straight ahead through the tip is across it.
  CHECK_FALSE(m.inverse(tip, ahead, 0.3).in_plane);
  CHECK(m.inverse(tip, ahead, 0.3).solutions.empty());
  p.tool.offset_m = -0.01;
  CHECK_THROWS_AS(p.validate(), ParameterError);
}

TEST_CASE("IK refuses approaches across the arm's plane, projectApproach puts them in it", "[robot]") {
  const YoubotModel m;
  const Eigen::Vector3d tip(0.1, -0.25, 0.6);  // ahead and to the right of joint 1
  const Eigen::Vector3d forward(0, 0, 1);
  CHECK_FALSE(m.inverse(tip, forward).in_plane);
  double dev = 0;
  const Eigen::Vector3d a = YoubotModel::projectApproach(tip, forward, &dev);
  CHECK(dev == Approx(std::atan2(0.1, 0.6 - YoubotModel::joint1Forward())).margin(1e-12));
  const IkResult r = m.inverse(tip, a);
  REQUIRE(r.in_plane);
  REQUIRE(!r.solutions.empty());
  for (const auto& s : r.solutions) {
    CHECK((m.forward(s.q).tip() - tip).norm() < 1e-9);
    CHECK((m.forward(s.q).approach() - a).norm() < 1e-9);
  }
}

TEST_CASE("the bracket turned up: projectApproach at a roll gives IK's plane, and the reach moves up by the bracket", "[robot]") {
  const YoubotModel m;
  const double C = m.params().tool.offset_m;
  const Eigen::Vector3d forward(0, 0, 1);
  for (double roll : {deg(167.0), deg(-167.0), deg(90.0), 0.0}) {
    CAPTURE(roll);
    for (const Eigen::Vector3d& tip : {Eigen::Vector3d(0.0, -0.5, 0.66), Eigen::Vector3d(0.15, -0.45, 0.64),
                                       Eigen::Vector3d(-0.1, -0.3, 0.7)}) {
      CAPTURE(tip.transpose());
      double dev = -1;
      const Eigen::Vector3d a = m.projectApproach(tip, forward, roll, &dev);
      REQUIRE(a.norm() == Approx(1.0).margin(1e-12));
      CHECK(dev == Approx(std::acos(a.dot(forward))).margin(1e-9));
      if (roll == 0.0) CHECK((a - YoubotModel::projectApproach(tip, forward)).norm() < 1e-12);
      const IkResult r = m.inverse(tip, a, roll);
      CHECK(r.in_plane);
      for (const auto& s : r.solutions) {
        CHECK((m.forward(s.q).tip() - tip).norm() < 1e-9);
        CHECK((m.forward(s.q).approach() - a).norm() < 1e-9);
      }
    }
  }
  // A horizontal push puts the wrist C cos(roll) below the tip (plus arm_link_5's own offset), so turning the
  // bracket from hanging (roll 0) to up (167 deg, joint 5's end) moves the highest reachable tip up by
  // C (1 - cos 167 deg) = 0.296 m, less the few tenths of a millimetre the bracket's sideways part costs the
  // radial reach. Straight ahead at 0.62 m from the base centre, the forward branch, 1 mm steps; 2 mm
  // tolerance.
  const auto highest = [&](double roll) {
    double best = -1;
    for (double h = 0.0; h <= 1.0; h += 0.001) {
      const Eigen::Vector3d tip(0.0, -h, 0.62);
      const Eigen::Vector3d a = m.projectApproach(tip, forward, roll, nullptr);
      for (const auto& s : m.inverse(tip, a, roll).solutions) {
        if (s.forward) best = h;  // the branch whose plane projectApproach gives
      }
    }
    return best;
  };
  const double h0 = highest(0.0), h167 = highest(deg(167.0));
  REQUIRE(h0 > 0);
  CHECK(h167 - h0 == Approx(C * (1 - std::cos(deg(167.0)))).margin(0.002));
}

TEST_CASE("reachable set with a horizontal approach agrees with brute-force joint sampling", "[robot]") {
  // The vertical plane straight ahead (heading 0, the push direction toward a wall); cells of 5 mm over
  // (forward, height). Brute force: q2, q3 on a 0.2 deg grid, q4 set so that the tool is horizontal (skipped
  // when outside its limits), q1 for headings 0 and 180 deg when within its limits. IK: at each cell centre.
  const YoubotModel m;
  const JointLimits l = m.params().limits;
  const double cell = 0.005, z0 = -0.6, y0 = -0.9;
  const int nz = 300, ny = 200;  // forward -0.6 .. 0.9 m, height 0 .. 1 m (base y = -height)
  std::vector<char> brute(nz * ny, 0), ik(nz * ny, 0);
  const double step = deg(0.2);
  for (double heading : {0.0, urdf::kPi}) {
    JointVector q;
    q[4] = urdf::kJ5Yaw;
    double q1 = urdf::kJ1Yaw - heading;
    if (q1 < l.lower[0]) q1 += 2 * urdf::kPi;
    if (q1 > l.upper[0]) continue;  // heading 180 deg is in joint 1's 22 deg gap
    q[0] = q1;
    const double alpha4 = heading == 0.0 ? urdf::kPi / 2 : -urdf::kPi / 2;  // tool toward base +z
    for (double q2 = l.lower[1]; q2 <= l.upper[1]; q2 += step) {
      for (double q3 = l.lower[2]; q3 <= l.upper[2]; q3 += step) {
        q[1] = q2;
        q[2] = q3;
        const double alpha3 = q2 + urdf::kJ2Pitch + q3 + urdf::kJ3Pitch;
        double q4 = alpha4 - alpha3 - urdf::kJ4Pitch;
        q4 = q4 - 2 * urdf::kPi * std::floor((q4 - l.lower[3]) / (2 * urdf::kPi));
        if (q4 > l.upper[3]) continue;
        q[3] = q4;
        const Eigen::Vector3d t = m.forward(q).tip();
        const int iz = int(std::floor((t.z() - z0) / cell)), iy = int(std::floor((t.y() - y0) / cell));
        if (iz >= 0 && iz < nz && iy >= 0 && iy < ny) brute[iy * nz + iz] = 1;
      }
    }
  }
  int n_ik = 0, n_brute = 0, both = 0, ik_only_interior = 0, brute_only_interior = 0;
  for (int iy = 0; iy < ny; ++iy) {
    for (int iz = 0; iz < nz; ++iz) {
      const Eigen::Vector3d c(0.0, y0 + (iy + 0.5) * cell, z0 + (iz + 0.5) * cell);
      ik[iy * nz + iz] = !m.inverse(c, Eigen::Vector3d::UnitZ()).solutions.empty();
    }
  }
  const auto all_around = [&](const std::vector<char>& v, int iy, int iz, char val) {
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        const int y = iy + dy, z = iz + dz;
        if (y < 0 || y >= ny || z < 0 || z >= nz) continue;
        if (v[y * nz + z] != val) return false;
      }
    return true;
  };
  for (int iy = 0; iy < ny; ++iy) {
    for (int iz = 0; iz < nz; ++iz) {
      const bool a = ik[iy * nz + iz], b = brute[iy * nz + iz];
      n_ik += a;
      n_brute += b;
      both += a && b;
      // Disagreement away from the set's boundary is an error: a cell IK reaches with no sample in it or
      // its neighbours, or a cell whose whole neighbourhood is sampled but IK does not reach.
      if (a && !b && all_around(brute, iy, iz, 0)) ++ik_only_interior;
      if (b && !a && all_around(brute, iy, iz, 1)) ++brute_only_interior;
    }
  }
  const double jaccard = double(both) / double(n_ik + n_brute - both);
  std::printf("reachable (horizontal approach): IK %d cells, brute force %d cells, both %d, Jaccard %.4f, "
              "interior disagreements %d / %d\n",
              n_ik, n_brute, both, jaccard, ik_only_interior, brute_only_interior);
  CHECK(n_ik > 1000);
  CHECK(ik_only_interior == 0);
  CHECK(brute_only_interior == 0);
  // The disagreements are the boundary ring: a cell the boundary crosses holds samples but its centre may be
  // outside (about one cell's width along the whole boundary).
  CHECK(jaccard > 0.9);
}

TEST_CASE("Kinect extrinsic equals the simulator's mock-up mount (data/mockup30)", "[robot]") {
  const auto sc = sim::makeScenario("mockup", 1);
  const Pose T_sim = sc->robotParams().T_base_camera;
  const Pose T = YoubotParams{}.T_base_camera;
  CHECK((T.matrix() - T_sim.matrix()).cwiseAbs().maxCoeff() < 1e-15);
  // The base frame of robot:: is sim::BasePose::toPose()'s: a camera pose is T_world_base * T_base_camera.
  const YoubotModel m;
  CHECK(YoubotModel::T_base_baselink().translation().y() == Approx(-urdf::kBaseLinkHeight));
  CHECK((kinectBox(m.params()).pose.translation() - (T * Eigen::Vector3d(0, 0, -0.03))).norm() < 1e-15);
}

TEST_CASE("capsule geometry: distances agree with dense sampling, link capsules enclose the URDF boxes", "[robot]") {
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  const auto rv = [&] { return Eigen::Vector3d(u(g), u(g), u(g)); };
  double worst_ss = 0, worst_sb = 0;
  for (int it = 0; it < 300; ++it) {
    const Eigen::Vector3d p0 = rv(), p1 = rv(), q0 = rv(), q1 = rv();
    const double d = segmentSegmentDistance(p0, p1, q0, q1);
    double best = 1e9;
    for (int i = 0; i <= 400; ++i)
      for (int j = 0; j <= 400; ++j)
        best = std::min(best, ((p0 + (p1 - p0) * (i / 400.0)) - (q0 + (q1 - q0) * (j / 400.0))).norm());
    REQUIRE(d <= best + 1e-12);  // exact minimum: never above a sample
    worst_ss = std::max(worst_ss, best - d);
    Box b;
    b.pose = Pose::Identity();
    b.pose.linear() = Eigen::AngleAxisd(u(g) * 10, rv().normalized()).toRotationMatrix();
    b.pose.translation() = rv();
    b.half = Eigen::Vector3d(0.05 + 0.1 * std::abs(u(g)), 0.02, 0.08);
    const double db = segmentBoxDistance(p0, p1, b);
    double bb = 1e9;
    for (int i = 0; i <= 20000; ++i) bb = std::min(bb, pointBoxDistance(p0 + (p1 - p0) * (i / 20000.0), b));
    REQUIRE(db <= bb + 1e-9);
    worst_sb = std::max(worst_sb, bb - db);
  }
  // Sampling steps: 1/400 of a segment (< 1.3 mm) and 1/20000 (< 26 um): the exact values are below the samples
  // by less than the step.
  CHECK(worst_ss < 1.3e-3);
  CHECK(worst_sb < 3e-5);
  // Each link capsule contains its URDF collision box (corners), in the link's own frame.
  const YoubotModel m;
  const ArmFk fk = m.forward(candlePose());
  const RobotBodies rb = robotBodies(m, fk);
  struct UrdfBox { int link, body; Eigen::Vector3d centre, size; };
  const UrdfBox boxes[] = {{2, kLink2, {0, -0.032, 0.078}, {0.074, 0.082, 0.222}},
                           {3, kLink3, {0, 0.028, 0.079}, {0.064, 0.054, 0.192}},
                           {4, kLink4, {0, -0.010, 0.029}, {0.058, 0.100, 0.118}}};
  for (const auto& ub : boxes) {
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d s((c & 1) ? 0.5 : -0.5, (c & 2) ? 0.5 : -0.5, (c & 4) ? 0.5 : -0.5);
      const Eigen::Vector3d corner = fk.links[ub.link] * (ub.centre + s.cwiseProduct(ub.size));
      const Capsule& cap = rb.arm[ub.body];
      CHECK(segmentSegmentDistance(corner, corner, cap.a, cap.b) <= cap.radius + 1e-12);
    }
  }
}

TEST_CASE("candle and park poses are collision-free against the robot itself, the park pose is out of view",
          "[robot]") {
  const YoubotModel m;
  Environment env;
  env.floor_planes.push_back(Plane(Eigen::Vector3d(0, -1, 0), 0.0));  // free side: above the floor (y < 0)
  const CollisionChecker cc(m, env);
  CHECK(cc.check(candlePose()).free);
  const CollisionReport rep = cc.check(parkPose());
  INFO(rep.what);
  CHECK(rep.free);
  CHECK_FALSE(cc.isFree(JointVector::Zero()));  // the folded rest pose lies on the Kinect (see docs/robot.md)
  // Park: links 3, 4 and the tool outside the Kinect's view frustum (640 x 480, f = 580 px), each capsule as
  // spheres along its axis. The turret and the root of link 2 are always in front of the simulator's camera
  // mount (0.10 m ahead, 0.33 m high; the arm's joint 1 is 0.167 m ahead): docs/robot.md.
  const RobotBodies rb = robotBodies(m, parkPose());
  const Pose T_cam_base = m.params().T_base_camera.inverse();
  for (int i = kLink3; i < kArmBodies; ++i) {
    for (int k = 0; k <= 20; ++k) {
      const Eigen::Vector3d p = T_cam_base * (rb.arm[i].a + (rb.arm[i].b - rb.arm[i].a) * (k / 20.0));
      const double r = rb.arm[i].radius;
      const bool visible = p.z() + r > 0.0 && std::abs(p.x()) - r < (320.0 / 580.0) * (p.z() + r) &&
                           std::abs(p.y()) - r < (240.0 / 580.0) * (p.z() + r);
      INFO(armBodyName(i) << " point " << k << " camera " << p.transpose());
      CHECK_FALSE(visible);
    }
  }
}

TEST_CASE("the Kinect's tilt turns its optical axis up about the motor's axis under the optical centre", "[robot][kinect]") {
  // Geometry, exactly: the pivot (pivot_below_m along the optical frame's y, which points down) does not
  // move, the optical centre moves on a circle of that radius about it, and +tilt turns z toward -y (up).
  const double pivot = 0.03;
  for (const double deg : {-27.0, -5.0, 0.0, 12.0, 27.0}) {
    const double t = deg * M_PI / 180.0;
    const Pose T = robot::kinectTiltMotion(t, pivot);
    INFO(deg << " deg");
    CHECK((T * Eigen::Vector3d(0, pivot, 0) - Eigen::Vector3d(0, pivot, 0)).norm() < 1e-12);
    const Eigen::Vector3d c = T * Eigen::Vector3d::Zero();
    CHECK((c - Eigen::Vector3d(0, pivot, 0)).norm() == Approx(pivot).margin(1e-12));
    const Eigen::Vector3d z = T.linear() * Eigen::Vector3d::UnitZ();
    CHECK(z.y() == Approx(-std::sin(t)).margin(1e-12));
    CHECK(z.z() == Approx(std::cos(t)).margin(1e-12));
    CHECK((T.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX()).norm() < 1e-12);  // the axis itself
  }
  robot::YoubotParams p;
  p.kinect_tilt_pivot_m = -0.01;
  CHECK_THROWS_AS(p.validate(), ParameterError);
}
