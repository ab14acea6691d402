// Soak (issue 11, item 2; docs/reliability.md): the simulator's mock-up sequences looped through one
// propagator (odom-refined, never reset, as on a robot working one wall for hours) and the diff of every
// consecutive pair, on one thread. Logs resident memory (/proc/self/statm) and the thread CPU time of each
// frame's propagation + diff, and checks every frame against the simulator's ground truth.
//
//   bench_soak [--frames N] [--seeds 1,2,3] [--work DIR] [--csv FILE] [--check]
//
// Sequences: data/mockup30 (seed 1) and the same mock-up simulated with further seeds (same wall, tubes and
// start pose, another demolition and odometry): after frame 29 of one the robot is back at the start facing
// an intact wall again, which the odom-refined propagator, registering to its frame 0, must simply follow.
// --check (the CTest `soak` label) exits 1 unless memory growth after warm-up is under --max-growth-mb and
// no trackable frame was lost and no plane off by more than 1 deg / 1 cm was reported as good. Time is
// reported, never asserted.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "demoseg/change/diff.hpp"
#include "demoseg/eval/metrics.hpp"
#include "demoseg/io/dataset.hpp"
#include "demoseg/registration/preprocess.hpp"
#include "demoseg/segmentation/propagator.hpp"
#include "demoseg/sim/simulate.hpp"
#include "machine.hpp"

using namespace demoseg;
namespace fs = std::filesystem;

namespace {

double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double rssMb() {
  std::ifstream in("/proc/self/statm");
  long size = 0, resident = 0;
  in >> size >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// One frame kept in memory: the soak measures the library, not PNG decoding.
struct Frame {
  DepthImage depth;
  LabelImage labels;
  Pose odometry, truth;
  double timestamp = 0;
  std::size_t wall_pixels = 0;  // ground truth: readings on the wall
};

struct Sequence {
  std::string name;
  CameraIntrinsics camera;
  Plane world_plane;
  std::vector<Frame> frames;
};

Sequence load(const std::string& folder, const std::string& name) {
  const io::Dataset ds = io::Dataset::open(folder);
  Sequence s;
  s.name = name;
  s.camera = ds.camera();
  s.world_plane = *ds.scene()->plane;
  for (std::size_t k = 0; k < ds.size(); ++k) {
    Frame f;
    f.depth = ds.depth(k);
    f.labels = *ds.labels(k);
    f.odometry = ds.odometry(k);
    f.truth = *ds.truePose(k);
    f.timestamp = ds.timestamp(k);
    for (std::size_t i = 0; i < f.labels.data.size(); ++i) f.wall_pixels += f.labels.data[i] == kWall && f.depth.data[i];
    s.frames.push_back(std::move(f));
  }
  return s;
}

// The diff's scan of a frame: its points in its own camera, placed by the propagator's pose.
change::Scan toScan(const ScanView& view, const Pose& T_0_k) {
  change::Scan s;
  s.points = view.points;
  s.width = view.width();
  s.height = view.height();
  s.T_common_sensor = T_0_k;
  return s;
}

struct Options {
  std::size_t frames = 10000;
  std::vector<std::uint64_t> seeds{1, 2, 3};
  std::string work, csv;
  bool check = false;
  double max_growth_mb = 5.0;
  std::size_t warmup = 1000;
  // A frame is trackable, by ground truth, when the wall fills a fair part of the view: this many of its
  // pixels measure the wall (frame 0 of the mock-up: ~95 000; a fully demolished stance still ~40 000).
  std::size_t min_wall_pixels = 20000;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_soak: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--frames") o.frames = std::stoul(value());
    else if (a == "--work") o.work = value();
    else if (a == "--csv") o.csv = value();
    else if (a == "--check") o.check = true;
    else if (a == "--max-growth-mb") o.max_growth_mb = std::stod(value());
    else if (a == "--warmup") o.warmup = std::stoul(value());
    else if (a == "--seeds") {
      o.seeds.clear();
      std::stringstream ss(value());
      std::string t;
      while (std::getline(ss, t, ',')) o.seeds.push_back(std::stoull(t));
    } else {
      std::fprintf(stderr, "bench_soak: unknown argument '%s'\n", a.c_str());
      std::exit(2);
    }
  }
  if (o.frames <= o.warmup || o.seeds.empty()) {
    std::fprintf(stderr, "bench_soak: --frames must exceed --warmup (%zu) and --seeds must not be empty\n", o.warmup);
    std::exit(2);
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = parse(argc, argv);
  std::printf("bench_soak: %s, %zu frames, seeds", bench::cpuModel().c_str(), opt.frames);
  for (auto s : opt.seeds) std::printf(" %llu", static_cast<unsigned long long>(s));
  std::printf("\n");
  const fs::path work = opt.work.empty() ? fs::temp_directory_path() / ("demoseg-soak-" + std::to_string(getpid()))
                                         : fs::path(opt.work);
  std::vector<Sequence> seqs;
  for (std::uint64_t seed : opt.seeds) {
    std::string folder = std::string(DEMOSEG_SOURCE_DIR) + "/data/mockup30";
    if (seed != 1) {  // data/mockup30 is seed 1
      sim::SimulateParams sp;
      sp.scenario = "mockup";
      sp.frames = 30;
      sp.seed = seed;
      sp.out = (work / ("mockup-seed" + std::to_string(seed))).string();
      sp.overwrite = true;
      sim::simulate(sp);
      folder = sp.out;
    }
    seqs.push_back(load(folder, "mockup seed " + std::to_string(seed)));
  }
  if (opt.work.empty()) fs::remove_all(work);

  PropagatorParams pp = variantParams("odom-refined");
  pp.threads = 1;
  Propagator prop(pp);
  change::DiffParams dp;
  dp.hull = change::HullMode::None;  // the 2.5D volume and the area: what the robot reads every step
  const change::ChangeDetector diff(dp);

  std::vector<double> rss, cpu, prop_cpu;
  // The machine is shared: thread CPU time per frame also moves with the load on the other cores (caches,
  // SMT siblings). A reference workload of constant size, run every 10th frame in the same process, separates
  // that from drift: frame 1 of the first sequence registered to its frame 0 by a propagator of its own, and
  // the same diff.
  const Sequence& rs = seqs.front();
  Propagator ref_prop(pp);
  ref_prop.process(rs.frames[0].depth, rs.camera, rs.frames[0].odometry, rs.frames[0].timestamp);
  const ScanView ref_view0 = prepareScan(rs.frames[0].depth, rs.camera);
  std::vector<double> ref_cpu, ref_at;  // reference CPU ms and the frame it was taken at
  auto referenceRun = [&](std::size_t n) {
    const double c0 = threadCpuMs();
    const FrameResult rr = ref_prop.process(rs.frames[1].depth, rs.camera, rs.frames[1].odometry, rs.frames[1].timestamp);
    const ScanView v1 = prepareScan(rs.frames[1].depth, rs.camera);
    diff.run(toScan(ref_view0, Pose::Identity()), toScan(v1, rr.pose), rr.plane.transformed(rr.pose));
    ref_cpu.push_back(threadCpuMs() - c0);
    ref_at.push_back(static_cast<double>(n));
  };
  rss.reserve(opt.frames);
  cpu.reserve(opt.frames);
  std::size_t lost_trackable = 0, lost = 0, degraded = 0, untrackable = 0, bad_ok = 0, diffs = 0;
  double worst_deg = 0, worst_mm = 0;
  std::FILE* csv = opt.csv.empty() ? nullptr : std::fopen(opt.csv.c_str(), "w");
  if (csv) std::fprintf(csv, "frame,sequence,index,status,cpu_ms,propagator_cpu_ms,rss_mb,angle_deg,offset_mm\n");
  std::optional<ScanView> before;
  Pose before_pose = Pose::Identity();
  Plane before_plane;
  const double t_start = threadCpuMs();
  for (std::size_t n = 0; n < opt.frames; ++n) {
    const std::size_t lap = n / 30;
    const Sequence& seq = seqs[lap % seqs.size()];
    const Frame& f = seq.frames[n % seq.frames.size()];
    if (n % 10 == 0) referenceRun(n);
    const double c0 = threadCpuMs();
    const FrameResult r = prop.process(f.depth, seq.camera, f.odometry, f.timestamp);
    const double c_prop = threadCpuMs();
    ScanView view = prepareScan(f.depth, seq.camera);
    if (r.status != FrameStatus::Lost) {
      if (before) {
        const change::DiffResult d = diff.run(toScan(*before, before_pose), toScan(view, r.pose), before_plane);
        diffs += d.status == change::DiffResult::Status::Ok;
      }
      before = std::move(view);
      before_pose = r.pose;
      before_plane = r.plane.transformed(r.pose);  // the diff's common frame is camera 0
    }
    const double c1 = threadCpuMs();
    cpu.push_back(c1 - c0);
    prop_cpu.push_back(c_prop - c0);
    rss.push_back(rssMb());
    // Score against the truth (outside the timed part).
    const bool trackable = f.wall_pixels >= opt.min_wall_pixels;
    untrackable += !trackable;
    lost += r.status == FrameStatus::Lost;
    degraded += r.status == FrameStatus::Degraded;
    if (r.status == FrameStatus::Lost && trackable) ++lost_trackable;
    const Plane truth = seq.world_plane.transformed(f.truth.inverse());
    const ScanView& tv = r.status != FrameStatus::Lost ? *before : view;  // this frame's points
    double ang = NAN, off = NAN;
    if (const auto centre = eval::wallCentre(tv, f.labels, truth)) {
      const auto e = eval::planeDisplacement(r.plane, truth, *centre);
      ang = e.angle_deg;
      off = e.offset_m * 1000;
      if (r.status == FrameStatus::Ok || r.status == FrameStatus::Feedback) {
        worst_deg = std::max(worst_deg, ang);
        worst_mm = std::max(worst_mm, off);
        if (!(ang <= 1.0 && off <= 10.0)) ++bad_ok;
      }
    }
    if (csv)
      std::fprintf(csv, "%zu,%zu,%zu,%s,%.3f,%.3f,%.3f,%.4f,%.3f\n", n, lap % seqs.size(), n % seq.frames.size(),
                   toString(r.status), c1 - c0, c_prop - c0, rss.back(), ang, off);
    if ((n + 1) % 1000 == 0) {
      std::printf("  frame %zu: rss %.1f MB, cpu median of the last 1000 %.2f ms, lost %zu\n", n + 1, rss.back(),
                  median(std::vector<double>(cpu.end() - 1000, cpu.end())), lost);
      std::fflush(stdout);
    }
  }
  if (csv) std::fclose(csv);
  const std::size_t w = opt.warmup;
  const double growth = rss.back() - rss[w - 1];
  double peak_after = 0;
  for (std::size_t i = w - 1; i < rss.size(); ++i) peak_after = std::max(peak_after, rss[i] - rss[w - 1]);
  const std::size_t win = std::min<std::size_t>(1000, opt.frames / 2);
  const double first = median(std::vector<double>(cpu.begin(), cpu.begin() + win));
  const double last = median(std::vector<double>(cpu.end() - win, cpu.end()));
  std::printf("bench_soak: %zu frames (%zu sequences looped, %zu consecutive diffs), %.0f s thread CPU in all\n",
              opt.frames, seqs.size(), diffs, (threadCpuMs() - t_start) / 1000);
  std::printf("  resident memory: %.1f MB at frame %zu, %.1f MB at frame %zu: growth %.2f MB (peak above frame %zu: "
              "%.2f MB; target < %.1f MB)\n",
              rss[w - 1], w, rss.back(), opt.frames, growth, w, peak_after, opt.max_growth_mb);
  std::printf("  per-frame thread CPU (propagation + diff), median: first %zu frames %.2f ms, last %zu %.2f ms: "
              "%+.1f %% (target within 10 %%)\n",
              win, first, win, last, 100.0 * (last - first) / first);
  auto refMedian = [&](double lo, double hi) {
    std::vector<double> v;
    for (std::size_t i = 0; i < ref_cpu.size(); ++i)
      if (ref_at[i] >= lo && ref_at[i] < hi) v.push_back(ref_cpu[i]);
    return median(v);
  };
  const double ref_first = refMedian(0, static_cast<double>(win));
  const double ref_last = refMedian(static_cast<double>(opt.frames - win), static_cast<double>(opt.frames));
  std::printf("  the same-process reference (constant work, every 10th frame): %.2f ms first, %.2f ms last: %+.1f %%; "
              "drift relative to it %+.1f %%\n",
              ref_first, ref_last, 100.0 * (ref_last - ref_first) / ref_first,
              100.0 * ((last / first) / (ref_last / ref_first) - 1.0));
  std::printf("  of which the propagator: median %.2f ms first, %.2f ms last\n",
              median(std::vector<double>(prop_cpu.begin(), prop_cpu.begin() + win)),
              median(std::vector<double>(prop_cpu.end() - win, prop_cpu.end())));
  std::printf("  lost %zu (of them trackable by ground truth: %zu; target 0), degraded %zu, untrackable %zu\n", lost,
              lost_trackable, degraded, untrackable);
  std::printf("  planes reported ok/feedback: worst %.3f deg, %.2f mm; off by more than 1 deg or 1 cm: %zu\n", worst_deg,
              worst_mm, bad_ok);
  if (!opt.check) return 0;
  bool ok = true;
  if (!(growth < opt.max_growth_mb)) {
    std::printf("bench_soak: FAIL: resident memory grew by %.2f MB after frame %zu (limit %.1f MB)\n", growth, w,
                opt.max_growth_mb);
    ok = false;
  }
  if (lost_trackable) {
    std::printf("bench_soak: FAIL: %zu trackable frames lost\n", lost_trackable);
    ok = false;
  }
  if (bad_ok) {
    std::printf("bench_soak: FAIL: %zu planes off by more than 1 deg / 1 cm reported as good\n", bad_ok);
    ok = false;
  }
  return ok ? 0 : 1;
}
