// libfreenect's event loop in a thread of our own: its depth and video callbacks copy each frame into a small
// queue, and read() waits on that queue with a deadline. See grabber.hpp and docs/kinect.md for why this is
// not libfreenect_sync.
#include "demoseg/kinect/grabber.hpp"

#include <dlfcn.h>
#include <libfreenect.h>
#include <libfreenect_registration.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstddef>
#include <cstring>
#include <deque>
#include <mutex>
#include <sstream>
#include <system_error>
#include <thread>
#include <type_traits>

#include "demoseg/kinect/fakenect.hpp"

namespace demoseg::kinect {

static_assert(sizeof(freenect_raw_tilt_state) == kFakenectTiltStateBytes,
              "fakenect's accelerometer dump is a freenect_raw_tilt_state");
// registration.hpp mirrors libfreenect_registration.h so that its header needs no libfreenect.
static_assert(sizeof(RegInfo) == sizeof(freenect_reg_info) &&
                  offsetof(RegInfo, dydydy_start) == offsetof(freenect_reg_info, dydydy_start) &&
                  offsetof(RegInfo, dx_beta_inc) == offsetof(freenect_reg_info, dx_beta_inc),
              "RegInfo mirrors freenect_reg_info");
static_assert(sizeof(RegPadInfo) == sizeof(freenect_reg_pad_info), "RegPadInfo mirrors freenect_reg_pad_info");
static_assert(sizeof(ZeroPlaneInfo) == sizeof(freenect_zero_plane_info) &&
                  offsetof(ZeroPlaneInfo, reference_pixel_size) ==
                      offsetof(freenect_zero_plane_info, reference_pixel_size),
              "ZeroPlaneInfo mirrors freenect_zero_plane_info");
static_assert(std::is_trivially_copyable_v<RegInfo> && std::is_trivially_copyable_v<RegPadInfo> &&
                  std::is_trivially_copyable_v<ZeroPlaneInfo>,
              "the mirrors are filled with memcpy");

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::size_t kDepthBytes = static_cast<std::size_t>(kWidth) * kHeight * 2;
constexpr std::size_t kRgbBytes = static_cast<std::size_t>(kWidth) * kHeight * 3;
std::atomic<bool> g_in_use{false};  // fakenect keeps its state in globals: one grabber per process

struct Rgb {
  std::uint32_t ticks = 0;
  std::vector<std::uint8_t> data;
};

std::uint32_t tickDistance(std::uint32_t a, std::uint32_t b) {  // wrap-around safe
  const std::uint32_t d = a - b;
  return std::min(d, static_cast<std::uint32_t>(0u - d));
}

}  // namespace

struct Grabber::State {
  mutable std::mutex m;
  std::mutex stop_m;  // held through a whole stop(): a second caller returns only once the device is closed
  std::condition_variable cv;
  GrabberParams p;
  Clock::time_point start = Clock::now();
  bool stopping = false;
  int loop_ended = 0;                // the event loop's negative return, once it ended
  std::deque<KinectFrame> pending;   // depth frames waiting for their RGB partner
  std::deque<Rgb> rgbs;              // the latest RGB frames
  std::deque<KinectFrame> ready;     // paired frames for read()
  std::size_t next_index = 0;
  bool have_prev_depth = false;
  std::uint32_t prev_depth_ticks = 0, period_ticks = 0;
  GrabberStats stats;

  void emit(KinectFrame f) {  // m held
    const Rgb* best = nullptr;
    for (const auto& r : rgbs)
      if (!best || tickDistance(r.ticks, f.depth_ticks) < tickDistance(best->ticks, f.depth_ticks)) best = &r;
    if (best) {
      f.rgb_ticks = best->ticks;
      f.raw.rgb = best->data;
      f.has_rgb = true;
    }
    f.index = next_index++;
    if (ready.size() >= std::max<std::size_t>(1, p.queue)) {
      ready.pop_front();
      ++stats.dropped_queue;
    }
    ready.push_back(std::move(f));
    cv.notify_all();
  }
  // A pending depth frame leaves when an RGB frame at least as new has arrived (its partner is then among the
  // held RGB frames), or when a newer depth frame arrived (the RGB stream lags or stopped).
  void pair() {  // m held
    while (!pending.empty()) {
      const std::uint32_t t = pending.front().depth_ticks;
      const bool rgb_caught_up = std::any_of(rgbs.begin(), rgbs.end(), [&](const Rgb& r) {
        return static_cast<std::int32_t>(r.ticks - t) >= 0;
      });
      if (!rgb_caught_up && pending.size() < 2) return;
      KinectFrame f = std::move(pending.front());
      pending.pop_front();
      emit(std::move(f));
    }
  }
  void onDepth(const void* data, std::uint32_t ticks) {
    KinectFrame f;
    f.depth_ticks = ticks;
    f.raw.depth.resize(static_cast<std::size_t>(kWidth) * kHeight);
    std::memcpy(f.raw.depth.data(), data, kDepthBytes);
    std::lock_guard<std::mutex> lock(m);
    f.timestamp = std::chrono::duration<double>(Clock::now() - start).count();
    if (have_prev_depth) {
      const std::uint32_t delta = ticks - prev_depth_ticks;
      if (delta > 0) {
        if (period_ticks == 0 || delta < period_ticks) period_ticks = delta;
        const double steps = std::round(static_cast<double>(delta) / period_ticks);
        if (steps > 1) stats.dropped_device += static_cast<std::size_t>(steps) - 1;
      }
    }
    have_prev_depth = true;
    prev_depth_ticks = ticks;
    pending.push_back(std::move(f));
    pair();
  }
  void onRgb(const void* data, std::uint32_t ticks) {
    Rgb r;
    r.ticks = ticks;
    r.data.assign(static_cast<const std::uint8_t*>(data), static_cast<const std::uint8_t*>(data) + kRgbBytes);
    std::lock_guard<std::mutex> lock(m);
    rgbs.push_back(std::move(r));
    while (rgbs.size() > 4) rgbs.pop_front();
    pair();
  }
};

namespace {

// The shared object that defines `addr` (dladdr), for messages.
std::string objectOf(const void* addr) {
  Dl_info info{};
  if (addr && dladdr(addr, &info) && info.dli_fname && *info.dli_fname) return info.dli_fname;
  return "an unknown object";
}

template <typename Fn>
Fn symbol(const char* name, const void*& where) {
  // RTLD_DEFAULT: the definition the dynamic linker would bind a direct call to (the program first, then its
  // libraries in load order), so the libfreenect actually loaded - real or fakenect - decides.
  where = dlsym(RTLD_DEFAULT, name);
  Fn fn = nullptr;
  static_assert(sizeof(fn) == sizeof(where), "function and data pointers have the same size on this platform");
  std::memcpy(&fn, &where, sizeof fn);
  return fn;
}

struct RegistrationLookup {
  std::shared_ptr<const DeviceRegistration> reg;
  std::string info;
};

// The device's registration through freenect_copy_registration, if the loaded libfreenect exports it. Not
// linked directly: Debian's fakenect libfreenect.so lacks it, and a direct reference would stop the binary from
// loading under fakenect at all.
RegistrationLookup copyDeviceRegistration(freenect_device* dev) {
  using Copy = freenect_registration (*)(freenect_device*);
  using Destroy = int (*)(freenect_registration*);
  const std::string fallback = "; using the documented default intrinsics and extrinsics (docs/kinect.md)";
  const void* copy_at = nullptr;
  const void* destroy_at = nullptr;
  const Copy copy = symbol<Copy>("freenect_copy_registration", copy_at);
  const Destroy destroy = symbol<Destroy>("freenect_destroy_registration", destroy_at);
  const void* open_at = nullptr;
  symbol<void*>("freenect_open_device", open_at);
  if (!copy || !destroy)
    return {nullptr, std::string("no device registration: the libfreenect loaded (") + objectOf(open_at) +
                         ") does not export " +
                         (!copy ? "freenect_copy_registration" : "freenect_destroy_registration") +
                         " (fakenect does not)" + fallback};
  freenect_registration r = copy(dev);
  auto reg = std::make_shared<DeviceRegistration>();
  // The mirrors are trivially copyable (static_asserts above); their member initialisers are what -Wclass-memaccess
  // objects to.
  std::memcpy(static_cast<void*>(&reg->reg_info), &r.reg_info, sizeof reg->reg_info);
  std::memcpy(static_cast<void*>(&reg->pad_info), &r.reg_pad_info, sizeof reg->pad_info);
  std::memcpy(static_cast<void*>(&reg->zero_plane), &r.zero_plane_info, sizeof reg->zero_plane);
  reg->const_shift = r.const_shift;
  if (r.raw_to_mm_shift)
    reg->raw_to_mm.assign(r.raw_to_mm_shift, r.raw_to_mm_shift + DeviceRegistration::kRawValues);
  if (r.depth_to_rgb_shift)
    reg->depth_to_rgb_shift.assign(r.depth_to_rgb_shift, r.depth_to_rgb_shift + DeviceRegistration::kMaxMm);
  if (r.registration_table)
    reg->table.assign(&r.registration_table[0][0], &r.registration_table[0][0] + 2 * kWidth * kHeight);
  destroy(&r);
  reg->source = "freenect_copy_registration in " + objectOf(copy_at);
  reg->sanitize();
  try {
    reg->validate();
  } catch (const Error& e) {
    return {nullptr, std::string("no usable device registration: ") + e.what() + fallback};
  }
  std::ostringstream info;
  const auto model = reg->equivalentModel();
  info << "device registration from " << reg->source << " (IR focal length " << reg->focalPx()
       << " px, IR-RGB baseline " << reg->zero_plane.dcmos_rcmos_dist << " cm, doff " << model.doff << ")";
  return {std::move(reg), info.str()};
}

void depthCallback(freenect_device* dev, void* data, std::uint32_t ticks) {
  static_cast<Grabber::State*>(freenect_get_user(dev))->onDepth(data, ticks);
}
void videoCallback(freenect_device* dev, void* data, std::uint32_t ticks) {
  static_cast<Grabber::State*>(freenect_get_user(dev))->onRgb(data, ticks);
}

}  // namespace

Grabber::Grabber(const GrabberParams& params) : params_(params) {
  if (!(params.timeout_s > 0) || !(params.first_timeout_s > 0))
    throw ParameterError("kinect grabber: timeouts must be > 0 s");
  if (params.queue == 0) throw ParameterError("kinect grabber: queue must hold at least 1 frame");
  if (params.device < 0) throw ParameterError("kinect grabber: device index must be >= 0");
  if (g_in_use.exchange(true))
    throw ParameterError("kinect grabber: one grabber per process (fakenect's state is global), and one is in use");
  state_ = std::make_shared<State>();
  state_->p = params;
  freenect_context* ctx = nullptr;
  freenect_device* dev = nullptr;
  const auto fail = [&](const std::string& what) {
    if (dev) freenect_close_device(dev);
    if (ctx) freenect_shutdown(ctx);
    g_in_use = false;
    throw DeviceError(what);
  };
  if (freenect_init(&ctx, nullptr) < 0 || !ctx) {
    ctx = nullptr;
    fail("no Kinect found: libfreenect could not initialise USB (freenect_init failed)");
  }
  freenect_set_log_level(ctx, FREENECT_LOG_FATAL);
  freenect_select_subdevices(ctx, FREENECT_DEVICE_CAMERA);
  const int n = freenect_num_devices(ctx);
  if (n <= params.device) {
    std::ostringstream msg;
    msg << "no Kinect found (libfreenect sees " << std::max(n, 0) << " device" << (n == 1 ? "" : "s")
        << ", index " << params.device << " requested): plug in a Kinect v1 and check its udev rules "
        << "(docs/kinect.md), or replay a recording with fakenect";
    fail(msg.str());
  }
  if (freenect_open_device(ctx, &dev, params.device) < 0 || !dev) {
    dev = nullptr;
    fail("no Kinect found: freenect_open_device(" + std::to_string(params.device) +
         ") failed (in use by another program, or no permission: see docs/kinect.md for the udev rules)");
  }
  if (freenect_set_depth_mode(dev, freenect_find_depth_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_DEPTH_11BIT)) < 0 ||
      freenect_set_video_mode(dev, freenect_find_video_mode(FREENECT_RESOLUTION_MEDIUM, FREENECT_VIDEO_RGB)) < 0)
    fail("the Kinect refused 640x480 11-bit depth + RGB video");
  {
    RegistrationLookup found = copyDeviceRegistration(dev);
    registration_ = std::move(found.reg);
    registration_info_ = std::move(found.info);
  }
  freenect_set_user(dev, state_.get());
  freenect_set_depth_callback(dev, depthCallback);
  freenect_set_video_callback(dev, videoCallback);
  if (freenect_start_depth(dev) < 0 || freenect_start_video(dev) < 0) fail("the Kinect did not start streaming");
  ctx_ = ctx;
  dev_ = dev;
  // The event loop. process_events_timeout returns at least every 100 ms on a device, so stop() can join it;
  // a negative return (USB error, unplugged device; fakenect at the end of its recording) ends the stream,
  // which read() then reports as a stall.
  try {
    loop_ = std::thread([s = state_, ctx] {
      for (;;) {
        timeval tv{0, 100000};
        {
          std::lock_guard<std::mutex> lock(s->m);
          if (s->stopping) break;
        }
        const int rc = freenect_process_events_timeout(ctx, &tv);
        if (rc == -10) continue;  // LIBUSB_ERROR_INTERRUPTED: a signal (Ctrl-C) arrived, the device is fine
        if (rc < 0) {
          std::lock_guard<std::mutex> lock(s->m);
          s->loop_ended = rc;
          s->cv.notify_all();
          break;
        }
      }
    });
  } catch (const std::system_error& e) {
    freenect_stop_depth(dev);
    freenect_stop_video(dev);
    ctx_ = dev_ = nullptr;
    fail(std::string("could not start libfreenect's event loop thread: ") + e.what());
  }
}

Grabber::~Grabber() { stop(); }

ReadResult Grabber::read() {
  ReadResult out;
  if (!state_) return out;
  State& s = *state_;
  const auto t0 = Clock::now();
  std::unique_lock<std::mutex> lock(s.m);
  const double timeout = s.have_prev_depth ? params_.timeout_s : std::max(params_.timeout_s, params_.first_timeout_s);
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout));
  s.cv.wait_until(lock, deadline, [&] { return s.stopping || !s.ready.empty(); });
  out.waited_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!s.ready.empty()) {
    out.status = ReadStatus::Frame;
    out.frame = std::move(s.ready.front());
    s.ready.pop_front();
    ++s.stats.delivered;
    return out;
  }
  if (s.stopping) return out;
  out.status = ReadStatus::Stalled;
  ++s.stats.stalls;
  std::ostringstream msg;
  msg << "the Kinect stalled: no frame for " << timeout << " s after " << s.stats.delivered
      << " frame" << (s.stats.delivered == 1 ? "" : "s")
      << (s.loop_ended ? " (libfreenect's event loop ended with " + std::to_string(s.loop_ended) +
                             ": the device was unplugged, or a fakenect recording reached its end)"
                       : " (the device stopped sending)");
  out.message = msg.str();
  return out;
}

void Grabber::stop() {
  if (!state_) return;
  std::lock_guard<std::mutex> stopping(state_->stop_m);
  {
    std::lock_guard<std::mutex> lock(state_->m);
    if (state_->stopping) return;
    state_->stopping = true;
    state_->cv.notify_all();
  }
  if (loop_.joinable()) loop_.join();
  auto* dev = static_cast<freenect_device*>(dev_);
  auto* ctx = static_cast<freenect_context*>(ctx_);
  if (dev) {
    freenect_stop_depth(dev);
    freenect_stop_video(dev);
    freenect_close_device(dev);
  }
  if (ctx) freenect_shutdown(ctx);
  dev_ = ctx_ = nullptr;
  g_in_use = false;
}

KinectCalibration Grabber::calibration() const {
  return registration_ ? KinectCalibration::fromDevice(registration_) : KinectCalibration{};
}

GrabberStats Grabber::stats() const {
  if (!state_) return {};
  std::lock_guard<std::mutex> lock(state_->m);
  return state_->stats;
}

}  // namespace demoseg::kinect
