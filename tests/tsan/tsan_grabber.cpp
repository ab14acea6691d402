// ThreadSanitizer driver for the Kinect grabber's event-loop thread (src/kinect/grabber.cpp; docs/reliability.md,
// "Sanitizers"): the real demoseg::kinect::Grabber on Debian's fakenect (LD_LIBRARY_PATH), which replays a
// recording through the libfreenect API and calls the grabber's callbacks on the grabber's own loop thread.
// `tsan_grabber SCRATCH_DIR` writes a recording into SCRATCH_DIR/recording (a planar wall that recedes three
// raw steps every frame, with dropouts; a colour pattern that names the frame), then replays it once per
// scenario, each in a child process of its own with FAKENECT_PATH on it (fakenect replays once per process).
// The callers' threads use the public API against the running loop: read() on one or two threads, stats()
// polled from another, stop() from another thread than the reader's, the destructor while frames arrive. A
// race is TSan's report and exit code 66; every frame is also compared with what was written (depth and colour,
// pixel by pixel; index, device timestamp, RGB pairing, order) and the statistics with what was delivered, so
// wrong behaviour fails too.
//
// Measured with the options of tests/tsan/CMakeLists.txt: with the lock of the loop thread's onRgb() removed,
// TSan reported the race in 10 of 10 runs (in every scenario), with onDepth()'s in 10 of 10 (3 or 4 scenarios).
// Not seen: a race whose access is inside an intercepted libc call. The gate's ignore_noninstrumented_modules=1
// (which libomp needs) makes clang 14's TSan on Linux ignore the memory accesses of every interceptor, memcpy
// included, whoever calls it: stats() without its lock copies the counters with memcpy and went unreported in
// 6 of 6 runs (reported in 4 of 4 with the option at 0, under which this program was clean in 4 of 4).
#include <spawn.h>
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "tsan_check.hpp"
#include "demoseg/kinect/fakenect.hpp"
#include "demoseg/kinect/grabber.hpp"

extern char** environ;

using namespace demoseg;
using namespace demoseg::kinect;
namespace fs = std::filesystem;
using tsan_check::Clock;

namespace {

constexpr std::size_t kFrames = 30;          // at 30 fps: one second of replay after a 0.5 s lead-in
constexpr std::uint32_t kTicksStep = 2000000;  // device ticks per frame; frame k has (k + 1) * kTicksStep
constexpr std::size_t kPixels = static_cast<std::size_t>(kWidth) * kHeight;

// Raw 11-bit disparity of frame k: affine in (u, v), i.e. a plane (inverse depth of a plane is affine in the
// pixel coordinates, and the Kinect's raw value is affine in inverse depth), three steps farther every frame.
std::uint16_t rawAt(int u, int v, std::size_t k) {
  if ((u * 7 + v * 13) % 101 == 0) return DepthModel::kNoReading;  // dropouts
  return static_cast<std::uint16_t>(600 + 3 * k + static_cast<std::size_t>(u + 2 * v) / 20);
}
void rgbAt(int u, int v, std::size_t k, std::uint8_t* px) {
  px[0] = static_cast<std::uint8_t>(u + 4 * k);
  px[1] = static_cast<std::uint8_t>(v);
  px[2] = static_cast<std::uint8_t>(8 * k);
}

std::string fileName(char type, double seconds, std::uint32_t ticks) {  // fakenect's "%c-%f-%u.<ext>"
  char buf[96];
  std::snprintf(buf, sizeof buf, "%c-%f-%u.%s", type, seconds, static_cast<unsigned>(ticks),
                type == 'd' ? "pgm" : type == 'r' ? "ppm" : "dump");
  return buf;
}

void writeFile(const fs::path& p, const std::string& header, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << header;
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error(p.string() + ": cannot write");
}

// The layout export-fakenect writes (src/kinect/fakenect.cpp): two accelerometer lines 0.5 s apart, then a
// depth and an RGB line per frame at 30 fps with the same device timestamp.
void writeRecording(const fs::path& dir) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream index(dir / "INDEX.txt");
  const std::vector<std::uint8_t> tilt(kFakenectTiltStateBytes, 0);
  const double start = 1000.0, lead_in = 0.5;
  for (double t : {start, start + lead_in}) {
    const std::string a = fileName('a', t, 0);
    writeFile(dir / a, "", tilt);
    index << a << "\n";
  }
  std::vector<std::uint8_t> depth(kPixels * 2), rgb(kPixels * 3);
  for (std::size_t k = 0; k < kFrames; ++k) {
    for (int v = 0; v < kHeight; ++v)
      for (int u = 0; u < kWidth; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * kWidth + u;
        const std::uint16_t raw = rawAt(u, v, k);
        depth[2 * i] = static_cast<std::uint8_t>(raw & 0xff);  // little-endian
        depth[2 * i + 1] = static_cast<std::uint8_t>(raw >> 8);
        rgbAt(u, v, k, &rgb[3 * i]);
      }
    const double t = start + lead_in + static_cast<double>(k) / 30.0;
    const auto ticks = static_cast<std::uint32_t>((k + 1) * kTicksStep);
    const std::string d = fileName('d', t, ticks), r = fileName('r', t, ticks);
    writeFile(dir / d, "P5 640 480 65535\n", depth);
    writeFile(dir / r, "P6 640 480 255\n", rgb);
    index << d << "\n" << r << "\n";
  }
  index.close();
  if (!index) throw std::runtime_error((dir / "INDEX.txt").string() + ": cannot write");
}

// ---- checks -------------------------------------------------------------------------------------------

using tsan_check::g_failures;
using tsan_check::g_scenario;
using tsan_check::since;

// Frame number of a delivered frame, from its device timestamp; kFrames if the timestamp is not one written.
std::size_t frameOf(const KinectFrame& f) {
  if (f.depth_ticks == 0 || f.depth_ticks % kTicksStep != 0 || f.depth_ticks / kTicksStep > kFrames) return kFrames;
  return f.depth_ticks / kTicksStep - 1;
}

// The frame is frame `frameOf(f)` of the recording, exactly: every depth value, every colour byte, paired
// with the RGB frame of the same instant. Returns that frame number (kFrames if wrong).
std::size_t checkFrame(const KinectFrame& f) {
  const std::size_t k = frameOf(f);
  CHECK(k < kFrames, "depth timestamp %u is none of the recording's", static_cast<unsigned>(f.depth_ticks));
  if (k >= kFrames) return kFrames;
  CHECK(f.has_rgb && f.rgb_ticks == f.depth_ticks, "frame %zu: RGB ticks %u (has_rgb %d)", k,
        static_cast<unsigned>(f.rgb_ticks), f.has_rgb);
  CHECK(f.raw.depth.size() == kPixels && f.raw.rgb.size() == 3 * kPixels, "frame %zu: %zu depth, %zu rgb values", k,
        f.raw.depth.size(), f.raw.rgb.size());
  if (f.raw.depth.size() != kPixels || f.raw.rgb.size() != 3 * kPixels) return kFrames;
  std::size_t bad_depth = 0, bad_rgb = 0;
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * kWidth + u;
      bad_depth += f.raw.depth[i] != rawAt(u, v, k);
      std::uint8_t px[3];
      rgbAt(u, v, k, px);
      bad_rgb += std::memcmp(px, &f.raw.rgb[3 * i], 3) != 0;
    }
  CHECK(bad_depth == 0 && bad_rgb == 0, "frame %zu: %zu depth values and %zu colours differ from the recording", k,
        bad_depth, bad_rgb);
  return bad_depth == 0 && bad_rgb == 0 ? k : kFrames;
}

// A thread that calls stats() (and the other const accessors) against the running loop until told to stop,
// and checks that what it sees only grows and never exceeds the recording.
class StatsPoller {
 public:
  explicit StatsPoller(const Grabber& g) : g_(g), t_([this] { run(); }) {}
  ~StatsPoller() { join(); }
  void join() {
    done_ = true;
    if (t_.joinable()) t_.join();
  }
  std::size_t polls() const { return polls_; }

 private:
  void run() {
    GrabberStats prev;
    while (!done_) {
      const GrabberStats s = g_.stats();
      CHECK(s.delivered >= prev.delivered && s.dropped_queue >= prev.dropped_queue && s.stalls >= prev.stalls,
            "stats went backwards");
      CHECK(s.delivered + s.dropped_queue <= kFrames && s.dropped_device == 0,
            "stats: %zu delivered, %zu + %zu dropped", s.delivered, s.dropped_queue, s.dropped_device);
      CHECK(g_.params().device == 0 && !g_.deviceRegistration() && !g_.calibration().device, "accessors changed");
      prev = s;
      ++polls_;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  const Grabber& g_;
  std::atomic<bool> done_{false};
  std::atomic<std::size_t> polls_{0};
  std::thread t_;
};

GrabberParams params(std::size_t queue, double timeout_s) {
  GrabberParams p;
  p.queue = queue;
  p.timeout_s = timeout_s;
  return p;
}

// ---- scenarios (one per process) ----------------------------------------------------------------------

// One reader takes the whole replay while another thread polls stats(); at the end of the recording the
// reader sees a stall and stops the grabber itself (what the tool does), with the poller still running.
void consumeAll() {
  Grabber g(params(kFrames, 0.5));
  CHECK(g.registrationInfo().find("fakenect") != std::string::npos, "not fakenect's libfreenect: %s",
        g.registrationInfo().c_str());
  bool second_refused = false;  // one grabber per process, whichever thread asks
  std::thread([&] {
    try {
      Grabber other;
    } catch (const ParameterError&) {
      second_refused = true;
    }
  }).join();
  CHECK(second_refused, "a second grabber was allowed while one streams");
  StatsPoller poller(g);
  std::vector<std::size_t> got;
  ReadResult last;
  std::thread reader([&] {
    while ((last = g.read()).status == ReadStatus::Frame) {
      const std::size_t k = checkFrame(last.frame);
      CHECK(last.frame.index == got.size() && k == got.size(), "frame %zu arrived as index %zu, %zu-th read", k,
            last.frame.index, got.size());
      got.push_back(k);
    }
    g.stop();
  });
  reader.join();
  const std::size_t polls = poller.polls();
  poller.join();
  CHECK(got.size() == kFrames, "%zu frames of %zu", got.size(), kFrames);
  CHECK(last.status == ReadStatus::Stalled && last.message.find("event loop ended") != std::string::npos,
        "the end of the recording was not a stall: status %d, '%s'", static_cast<int>(last.status),
        last.message.c_str());
  const GrabberStats s = g.stats();
  CHECK(s.delivered == kFrames && s.dropped() == 0 && s.stalls == 1, "stats: %zu delivered, %zu dropped, %zu stalls",
        s.delivered, s.dropped(), s.stalls);
  CHECK(g.read().status == ReadStatus::Stopped, "read() after stop()");
  CHECK(polls > 10, "the poller ran %zu times", polls);
}

// Two readers share the stream: every frame goes to exactly one of them, each in order.
void twoReaders() {
  Grabber g(params(kFrames, 0.5));
  StatsPoller poller(g);
  std::vector<std::size_t> got[2];
  ReadStatus end[2] = {ReadStatus::Frame, ReadStatus::Frame};
  std::vector<std::thread> readers;
  for (int r = 0; r < 2; ++r)
    readers.emplace_back([&, r] {
      ReadResult res;
      while ((res = g.read()).status == ReadStatus::Frame) {
        const std::size_t k = checkFrame(res.frame);
        CHECK(res.frame.index == k, "frame %zu has index %zu", k, res.frame.index);
        CHECK(got[r].empty() || k > got[r].back(), "reader %d: frame %zu after %zu", r, k, got[r].back());
        got[r].push_back(k);
      }
      end[r] = res.status;
    });
  for (auto& t : readers) t.join();
  poller.join();
  std::set<std::size_t> all(got[0].begin(), got[0].end());
  all.insert(got[1].begin(), got[1].end());
  CHECK(all.size() == kFrames && got[0].size() + got[1].size() == kFrames, "%zu + %zu frames, %zu distinct",
        got[0].size(), got[1].size(), all.size());
  CHECK(end[0] == ReadStatus::Stalled && end[1] == ReadStatus::Stalled, "readers ended with %d, %d",
        static_cast<int>(end[0]), static_cast<int>(end[1]));
  const GrabberStats s = g.stats();
  CHECK(s.delivered == kFrames && s.dropped() == 0 && s.stalls == 2, "stats: %zu delivered, %zu dropped, %zu stalls",
        s.delivered, s.dropped(), s.stalls);
  std::printf("%s: %zu + %zu frames\n", g_scenario, got[0].size(), got[1].size());
}

// stop() from another thread while the reader waits in read() and the replay is mid-way: the reader gets
// Stopped (not a stall), stop() returns promptly, the rest of the recording is never processed, and a second
// stop() (the reader's, concurrent with the first) is harmless.
void stopWhileReading() {
  Grabber g(params(2, 2.0));
  StatsPoller poller(g);
  std::atomic<std::size_t> n{0};
  std::atomic<bool> reader_done{false};
  ReadStatus end = ReadStatus::Frame;
  std::thread reader([&] {
    ReadResult res;
    std::size_t prev = kFrames;
    while ((res = g.read()).status == ReadStatus::Frame) {
      const std::size_t k = checkFrame(res.frame);
      CHECK(prev == kFrames || k > prev, "frame %zu after %zu", k, prev);
      prev = k;
      ++n;
    }
    end = res.status;
    reader_done = true;
    g.stop();
    // This stop() runs beside the main thread's, and returns only once that one has closed the device: a
    // new grabber may start at once (before the fix, the second caller returned while the first was still
    // joining the loop, and this one was refused as a second grabber in the process).
    try {
      Grabber again(params(2, 2.0));
    } catch (const std::exception& e) {
      CHECK(false, "a grabber right after stop() returned: %s", e.what());
    }
  });
  while (n < 3 && !reader_done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const auto t0 = Clock::now();
  g.stop();
  const double stop_s = since(t0);
  reader.join();
  poller.join();
  const GrabberStats s = g.stats();
  CHECK(end == ReadStatus::Stopped, "the reader ended with %d", static_cast<int>(end));
  CHECK(stop_s < 2.0, "stop() took %.3f s", stop_s);
  // fakenect never replays faster than recorded: after 3 frames most of the second is still to come, and it
  // would have been emitted if stop() waited for the replay's end (a reader starved for that long aside).
  CHECK(s.delivered + s.dropped_queue < kFrames, "%zu frames emitted: stop() did not stop the replay",
        s.delivered + s.dropped_queue);
  CHECK(s.delivered == n && s.stalls == 0, "stats: %zu delivered (%zu read), %zu stalls", s.delivered, n.load(),
        s.stalls);
  std::printf("%s: stop() after %zu frames took %.3f s\n", g_scenario, n.load(), stop_s);
}

// The destructor while the loop thread is mid-replay (a poller ran until just before); then a new grabber
// may be created in the same process, delivers later frames of the recording (fakenect goes on where the
// first one left off) indexed from 0, and is destroyed with its loop running too.
void destroyWhileStreaming() {
  std::optional<Grabber> g;
  g.emplace(params(2, 2.0));
  std::size_t last = kFrames;
  {
    StatsPoller poller(*g);
    for (int i = 0; i < 3; ++i) {
      const ReadResult r = g->read();
      CHECK(r.status == ReadStatus::Frame, "read %d: status %d", i, static_cast<int>(r.status));
      if (r.status == ReadStatus::Frame) last = checkFrame(r.frame);
    }
  }
  auto t0 = Clock::now();
  g.reset();
  const double first_s = since(t0);
  CHECK(first_s < 2.0, "the destructor took %.3f s", first_s);
  g.emplace(params(2, 2.0));
  const ReadResult r = g->read();
  CHECK(r.status == ReadStatus::Frame, "the second grabber: status %d", static_cast<int>(r.status));
  if (r.status == ReadStatus::Frame) {
    const std::size_t k = checkFrame(r.frame);
    CHECK(r.frame.index == 0 && last < kFrames && k > last && k < kFrames,
          "the second grabber's first frame: index %zu, frame %zu after %zu", r.frame.index, k, last);
  }
  t0 = Clock::now();
  g.reset();
  const double second_s = since(t0);
  CHECK(second_s < 2.0, "the second destructor took %.3f s", second_s);
  std::printf("%s: destructors took %.3f and %.3f s\n", g_scenario, first_s, second_s);
}

// A consumer slower than the stream with a 1-frame queue: the oldest frames are dropped (counted), every frame
// is delivered or counted, the newest is never the one lost, order is kept.
void slowConsumer() {
  Grabber g(params(1, 0.5));
  StatsPoller poller(g);
  std::vector<std::size_t> got;
  ReadResult res;
  std::thread reader([&] {
    while ((res = g.read()).status == ReadStatus::Frame) {
      const std::size_t k = checkFrame(res.frame);
      CHECK(res.frame.index == k && (got.empty() || k > got.back()), "frame %zu (index %zu) after %zu", k,
            res.frame.index, got.empty() ? kFrames : got.back());
      got.push_back(k);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  reader.join();
  poller.join();
  const GrabberStats s = g.stats();
  CHECK(res.status == ReadStatus::Stalled, "ended with %d", static_cast<int>(res.status));
  CHECK(s.delivered == got.size() && s.delivered + s.dropped_queue == kFrames && s.dropped_queue > 0,
        "%zu delivered (%zu read), %zu dropped", s.delivered, got.size(), s.dropped_queue);
  CHECK(!got.empty() && got.back() == kFrames - 1, "the last frame read is %zu", got.empty() ? kFrames : got.back());
  std::printf("%s: %zu delivered, %zu dropped\n", g_scenario, s.delivered, s.dropped_queue);
}

struct Scenario {
  const char* name;
  void (*run)();
};
const Scenario kScenarios[] = {{"consume-all", consumeAll},
                               {"two-readers", twoReaders},
                               {"stop-while-reading", stopWhileReading},
                               {"destroy-while-streaming", destroyWhileStreaming},
                               {"slow-consumer", slowConsumer}};

int runScenario(const Scenario& sc) {
  g_scenario = sc.name;
  const auto t0 = Clock::now();
  try {
    sc.run();
  } catch (const std::exception& e) {
    CHECK(false, "exception: %s", e.what());
  }
  if (g_failures) std::printf("%s: FAILED (%d checks), %.2f s\n", sc.name, g_failures, since(t0));
  else std::printf("%s: ok, %.2f s\n", sc.name, since(t0));
  return g_failures ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  if (argc == 3 && std::strcmp(argv[1], "--scenario") == 0) {
    for (const auto& sc : kScenarios)
      if (std::strcmp(argv[2], sc.name) == 0) return runScenario(sc);
    std::fprintf(stderr, "tsan_grabber: no scenario '%s'\n", argv[2]);
    return 2;
  }
  if (argc != 2) {
    std::fprintf(stderr, "usage: tsan_grabber SCRATCH_DIR (the recording goes to SCRATCH_DIR/recording), with "
                         "LD_LIBRARY_PATH=<libdir>/fakenect (CTest runs it so: tests/tsan/CMakeLists.txt)\n");
    return 2;
  }
  const fs::path rec = fs::path(argv[1]) / "recording";
  try {
    writeRecording(rec);
    // The project's validator reads it as fakenect will (fakenect itself exit()s on a bad file).
    const auto entries = checkFakenectRecording(rec.string());
    if (entries.size() != 2 + 2 * kFrames || readFakenectDepth(entries[2].file)[kWidth + 1] != rawAt(1, 1, 0))
      throw std::runtime_error("the recording does not read back as written");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tsan_grabber: %s\n", e.what());
    return 2;
  }
  setenv("FAKENECT_PATH", rec.c_str(), 1);  // for the children's fakenect
  int rc = 0;
  for (const auto& sc : kScenarios) {
    char scenario_flag[] = "--scenario";
    char* child_argv[] = {argv[0], scenario_flag, const_cast<char*>(sc.name), nullptr};
    pid_t pid = 0;
    int status = 0;
    if (posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, child_argv, environ) != 0 ||
        waitpid(pid, &status, 0) != pid) {
      std::printf("%s: could not run it\n", sc.name);
      rc = rc ? rc : 1;
      continue;
    }
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (code != 0) {
      std::printf("%s: exit %d%s\n", sc.name, code, code == 66 ? " (ThreadSanitizer report)" : "");
      if (rc != 66) rc = code;  // a race's 66 wins: it is what the gate looks for
    }
  }
  std::printf("tsan_grabber: %s\n", rc ? "FAILED" : "all scenarios passed");
  return rc;
}
