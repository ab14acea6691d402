// ThreadSanitizer driver for demoseg's own OpenMP stages (docs/reliability.md, "Sanitizers"): preparation
// with normals (src/registration/preprocess.cpp) and the classification (src/segmentation/classify.cpp), on
// 1 and then 2 threads, on a synthetic 640x480 wall with a tube in front of it. A race is TSan's report and
// exit code; the labels of 2 threads must also equal those of 1 (the stages are deterministic by design).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "demoseg/registration/preprocess.hpp"
#include "demoseg/segmentation/classify.hpp"
#include "demoseg/segmentation/wall_plane.hpp"

using namespace demoseg;

int main() {
  const CameraIntrinsics cam{640, 480, 525.0, 525.0, 319.5, 239.5, 1000.0};
  DepthImage depth(640, 480);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      double z = 1.0 + 0.0002 * u;                     // a wall, slightly turned
      if (std::abs(u - 320) < 25) z -= 0.08;           // a tube in front of it
      if ((u * 7 + v * 13) % 97 == 0) z = 0;           // dropouts
      depth.at(u, v) = static_cast<std::uint16_t>(std::lround(z * cam.depth_scale));
    }
  int bad = 0;
  LabelImage ref;
  // TSan sees a race only while both threads' accesses are in its shadow history: with the classification's
  // reduction removed (a real race, wrong counts), the default history caught it in 14 of 20 processes of
  // twelve runs each, history_size=7 (tests/tsan/CMakeLists.txt) in 30 of 30.
  std::vector<int> runs{1};
  runs.insert(runs.end(), 12, 2);
  for (int threads : runs) {
    ScanParams sp;
    sp.threads = threads;
    sp.compute_normals = true;
    const ScanView view = prepareScan(depth, cam, sp);
    const WallPlaneResult wall = detectWallPlane(view, WallPlaneParams{}, DepthNoiseModel{});
    ClassifyParams cp;
    cp.threads = threads;
    ClassifyStats st;
    const LabelImage labels = classifyPoints(view, wall.plane, &wall.region, cp, DepthNoiseModel{}, &st);
    if (threads == 1) ref = labels;
    else if (labels.data != ref.data) ++bad;
    if (threads == 1 || bad)
      std::printf("threads %d: %zu samples, wall %zu obstacle %zu other %zu\n", threads, view.samples.size(),
                  st.wall, st.obstacle, st.other);
  }
  if (ref.data.empty() || ref.data.size() != 640u * 480u) ++bad;
  if (bad) std::printf("labels differ between 1 and 2 threads\n");
  return bad ? 1 : 0;
}
