// Laser designation (issue 8): the hand-tremor sweep (0.5-5 mrad RMS) with detection, false-spot, 3D-error
// and dwell figures against the simulator's ground truth, and the spot compositing speed (target >= 200
// frames/s) with two same-process references: the full-frame compositor and re-rendering the Kinect frame.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "../tests/hri/hri_support.hpp"
#include "machine.hpp"

using namespace hri_test;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 3;
  const int frames = argc > 2 ? std::atoi(argv[2]) : 900;
  std::printf("bench_designation: %d seeds x %d frames at 30 Hz, camera 1.5 m from the wall, supervisor 1.5-3 m\n",
              seeds, frames);
  std::printf("%-10s %9s %9s %9s %9s %9s %9s %9s %9s %9s %9s\n", "tremor", "found%", "false%", "err3d_mm", "dwells",
              "one_wp%", "transit", "wp_err_mm", "ack_ms", "ack_max", "ack<100%");
  for (double mrad : {0.5, 1.0, 2.0, 3.0, 5.0}) {
    int visible = 0, found = 0, absent = 0, false_spots = 0, dwells = 0, one = 0, transit = 0;
    std::vector<double> errs, wp_errs, acks;
    for (int s = 1; s <= seeds; ++s) {
      sim::DesignationParams sp;
      sp.tremor_rms_rad = mrad * 1e-3;
      const Run r = runEpisode(static_cast<std::uint64_t>(s), frames, sp);
      const SpotFigures f = spotFigures(r);
      visible += f.visible;
      found += f.found;
      absent += f.absent;
      false_spots += f.false_spots;
      errs.insert(errs.end(), f.errors_m.begin(), f.errors_m.end());
      const DwellFigures d = dwellFigures(r, 2.5);
      dwells += d.dwells;
      one += d.exactly_one;
      transit += d.in_transit;
      for (const auto& w : r.waypoints)
        for (const auto& dd : r.episode->dwells())
          if (w.time_s >= dd.start_s && w.time_s <= dd.end_s + 0.2) {
            wp_errs.push_back((w.point - dd.target_camera).norm());
            acks.push_back(std::abs(w.time_s - dd.start_s - 2.5));
          }
    }
    auto median = [](std::vector<double> v) {
      if (v.empty()) return 0.0;
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    // The acknowledgement's offset from T after the true dwell start: median, worst, share within 100 ms.
    double ack_max = 0;
    int ack_in = 0;
    for (double a : acks) {
      ack_max = std::max(ack_max, a);
      ack_in += a <= 0.1;
    }
    std::printf("%-10s %9.2f %9.3f %9.2f %9d %9.1f %9d %9.2f %9.0f %9.0f %9.1f\n",
                (std::to_string(mrad).substr(0, 3) + " mrad").c_str(), 100.0 * found / std::max(1, visible),
                100.0 * false_spots / std::max(1, absent), median(errs) * 1e3, dwells, 100.0 * one / std::max(1, dwells),
                transit, median(wp_errs) * 1e3, median(acks) * 1e3, ack_max * 1e3,
                100.0 * ack_in / std::max<std::size_t>(1, acks.size()));
  }

  // Compositing speed: the background once, the spot per frame.
  const sim::DesignationEpisode e(1, 900);
  RgbImage img;
  auto time_it = [&](auto&& fn, int n) {
    const auto t0 = Clock::now();
    for (int i = 0; i < n; ++i) fn(i);
    return std::chrono::duration<double>(Clock::now() - t0).count() / n;
  };
  const double windowed = time_it([&](int i) { e.render(i % e.frames(), &img); }, 3000);
  const double full = time_it(
      [&](int i) {
        img = e.background();
        const int k = i % e.frames();
        if (e.truth(k).visible) sim::compositeSpotFullFrame(&img, e.appearance(k));
      },
      200);
  sim::Rng rng = sim::Rng::stream(1, 77);
  const double rerender =
      time_it([&](int) { (void)sim::renderKinect(e.scenario().scene(), e.camera(), e.params().kinect, rng); }, 5);
  std::printf("compositing: %.0f frames/s (%.3f ms/frame; target >= 200); full-frame reference %.0f frames/s "
              "(%.2f ms, %.1fx slower); re-rendering the Kinect frame %.1f frames/s (%.1f ms, %.0fx slower)\n",
              1.0 / windowed, windowed * 1e3, 1.0 / full, full * 1e3, full / windowed, 1.0 / rerender, rerender * 1e3,
              rerender / windowed);
  std::printf("machine: %s, one thread\n", demoseg::bench::cpuModel().c_str());
  return 0;
}
