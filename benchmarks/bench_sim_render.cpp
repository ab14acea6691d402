// Simulator render speed (issue 3: a frame well under 1 s on one thread). It was a timed test, which failed
// under AddressSanitizer for no fault of the code; speed is measured here instead, beside a reference run in
// the same process: the same frame rendered as ideal geometry (noise = false: the ray cast alone), so the
// ratio is the cost of the sensor model (projector shadow rays, dropouts, noise, quantization).
//
//   bench_sim_render [frames]     (default 9)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "demoseg/sim/mockup.hpp"
#include "demoseg/sim/robot.hpp"
#include "machine.hpp"

using namespace demoseg;

using bench::median;

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 9;
  if (frames < 1) {
    std::fprintf(stderr, "bench_sim_render: frames must be >= 1 (got '%s')\n", argv[1]);
    return 2;
  }
  sim::MockupScenario s(1);
  const Pose T = s.startPose().toPose() * s.robotParams().T_base_camera;
  sim::KinectParams kinect, ideal;
  ideal.noise = false;
  std::vector<double> full, ref;
  for (int i = 0; i < frames; ++i) {
    for (int which = 0; which < 2; ++which) {  // interleaved: both runs see the same machine load
      sim::Rng rng(static_cast<std::uint64_t>(i));
      const auto t0 = std::chrono::steady_clock::now();
      const auto f = sim::renderKinect(s.scene(), T, which == 0 ? kinect : ideal, rng);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      (which == 0 ? full : ref).push_back(ms);
      if (f.depth.width != 640) return 1;
    }
  }
  std::printf("machine: %s; mockup frame 640x480, %d renders each, one thread\n", bench::cpuModel().c_str(), frames);
  std::printf("  Kinect model     median %8.1f ms\n", median(full));
  std::printf("  ideal geometry   median %8.1f ms (reference)\n", median(ref));
  std::printf("  ratio            %8.2f x\n", median(full) / median(ref));
  return 0;
}
