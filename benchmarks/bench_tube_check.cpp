// The tube check's cost (docs/autonomy.md "Relocation"): a pose checked on the tubes across the wall, once
// where it is consistent (what every relocation pays) and once where it slid 5 cm along the wall (the
// +-15 cm search). Reference run in the same process: one pass over the same depth image counting its
// readings (what the loop does to every frame anyway), so the ratios say what the check adds to a frame.
//
//   bench_tube_check [repeats]     (default 200)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "demoseg/autonomy/landmarks.hpp"
#include "demoseg/autonomy/sim_robot.hpp"
#include "demoseg/sim/mockup.hpp"
#include "machine.hpp"

using namespace demoseg;

using bench::median;

namespace {
template <class F>
double timeUs(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 200;
  if (repeats < 1) {
    std::fprintf(stderr, "bench_tube_check: repeats must be >= 1 (got '%s')\n", argv[1]);
    return 2;
  }
  // The 1.0 x 0.6 m wall of 10 x 5 x 4 cm bricks with 3 tubes (issue 7, item 8), seed 20, 0.70 m from it,
  // 15 cm left of its middle: a vertical tube in view.
  const Eigen::Vector3d brick(0.10, 0.05, 0.04);
  autonomy::SimRobotParams p = autonomy::simWall(20, 1.0, 0.6, 3, 0, &brick);
  p.start_distance_min_m = p.start_distance_max_m = 0.70;
  p.start_yaw_max_deg = 0;
  p.start_lateral_max_m = 0;
  autonomy::SimRobot robot(p);
  robot.moveBase(0.15, 0, 0);
  const autonomy::Snapshot snap = robot.snapshot();
  const Pose T = robot.trueBase() * robot.model().params().T_base_camera;
  sim::MockupScenario m(p.seed, p.wall);
  std::vector<robot::Capsule> tubes;
  for (const auto& t : m.tubes()) tubes.push_back(robot::capsuleOf(t.cylinder));
  const Eigen::Vector3d along(1, 0, 0);  // the world's x runs along the wall
  Pose slid = Pose::Identity();
  slid.translation() = 0.05 * along;
  const autonomy::TubeCheckParams tp;
  const autonomy::TubeVerdict at_truth = autonomy::verifyOnTubes(snap.depth, snap.camera, T, tubes, along, tp);
  const autonomy::TubeVerdict at_slide = autonomy::verifyOnTubes(snap.depth, snap.camera, slid * T, tubes, along, tp);
  if (!at_truth.evidence || !at_truth.consistent || !at_slide.relocalised) {
    std::fprintf(stderr, "bench_tube_check: the view does not exercise the check (evidence %d, consistent %d, "
                         "re-localised %d)\n", at_truth.evidence, at_truth.consistent, at_slide.relocalised);
    return 1;
  }
  std::vector<double> accept, search, ref;
  std::size_t sink = 0;
  for (int i = 0; i < repeats; ++i) {  // interleaved: all three see the same machine load
    accept.push_back(timeUs([&] { sink += autonomy::verifyOnTubes(snap.depth, snap.camera, T, tubes, along, tp).consistent; }));
    search.push_back(timeUs([&] { sink += autonomy::verifyOnTubes(snap.depth, snap.camera, slid * T, tubes, along, tp).relocalised; }));
    ref.push_back(timeUs([&] { sink += std::size_t(std::count_if(snap.depth.data.begin(), snap.depth.data.end(), [](std::uint16_t r) { return r != 0; })); }));
  }
  std::printf("machine: %s; 1.0 x 0.6 m wall seed 20, %dx%d depth, %zu tubes, %d repeats, one thread (checksum %zu)\n",
              bench::cpuModel().c_str(), snap.depth.width, snap.depth.height, tubes.size(), repeats, sink % 2);
  std::printf("  consistent pose (%d samples)        median %9.1f us\n", at_truth.at_pose.evaluable(), median(accept));
  std::printf("  slid 5 cm, re-localised %5.1f mm    median %9.1f us\n", 1e3 * at_slide.shift_m, median(search));
  std::printf("  one pass over the depth image       median %9.1f us (reference)\n", median(ref));
  std::printf("  ratios                              %.2f x, %.2f x\n", median(accept) / median(ref), median(search) / median(ref));
  return 0;
}
