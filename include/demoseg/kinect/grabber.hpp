#pragma once
// A Kinect v1 frame grabber on libfreenect, with the fault handling a robot needs: every read has a timeout,
// a stall is reported as such (not a hang), frames lost by the device or by a slow consumer are counted, and
// stop() always returns. docs/kinect.md describes the behaviour, and why it drives libfreenect's event loop
// itself rather than through libfreenect_sync (whose reads block for ever, and which frees the frame buffer
// under a reader when the stream ends).
//
// Mode: 11-bit raw depth + RGB video at 640x480 (FREENECT_RESOLUTION_MEDIUM), the only mode fakenect replays,
// so that a recording replays through the very same code path as the device. fakenect keeps its replay state
// in globals: one Grabber at a time per process.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "demoseg/core/error.hpp"
#include "demoseg/kinect/calibration.hpp"

namespace demoseg::kinect {

/// No Kinect, or the device failed (unplugged, USB error). The message says which. (demoseg::DeviceError,
/// core/error.hpp, so that code without the adapter can tell it apart.)
using DeviceError = demoseg::DeviceError;

struct GrabberParams {
  int device = 0;              ///< libfreenect device index
  double timeout_s = 2.0;      ///< read() waits at most this long for a frame; then it reports a stall
  double first_timeout_s = 5.0;  ///< the same before the first frame (a Kinect takes about a second to start)
  std::size_t queue = 2;       ///< frames held for the consumer; when full the oldest is dropped (counted)
};

/// One depth frame with the RGB frame nearest to it in device time.
struct KinectFrame {
  std::size_t index = 0;            ///< 0, 1, 2, ... in delivery order
  double timestamp = 0.0;           ///< seconds since the grabber started (host monotonic clock, at arrival)
  std::uint32_t depth_ticks = 0;    ///< the device's depth timestamp
  std::uint32_t rgb_ticks = 0;      ///< the device's timestamp of the paired RGB frame
  bool has_rgb = false;             ///< false if no RGB frame had arrived (raw.rgb then empty)
  RawFrame raw;
};

struct GrabberStats {
  std::size_t delivered = 0;        ///< frames returned by read()
  std::size_t dropped_device = 0;   ///< depth frames missing from the device's timestamp sequence
  std::size_t dropped_queue = 0;    ///< frames discarded because the consumer did not keep up (queue full)
  std::size_t stalls = 0;           ///< read() calls that timed out
  std::size_t dropped() const { return dropped_device + dropped_queue; }
};

enum class ReadStatus { Frame, Stalled, Stopped };

struct ReadResult {
  ReadStatus status = ReadStatus::Stopped;
  KinectFrame frame;     ///< valid when status == Frame
  double waited_s = 0;   ///< how long read() waited
  std::string message;   ///< for Stalled: what happened
};

class Grabber {
 public:
  /// Opens the device (throws DeviceError "no Kinect found ..." if there is none) and starts streaming.
  explicit Grabber(const GrabberParams& params = {});
  ~Grabber();  ///< stop()
  Grabber(const Grabber&) = delete;
  Grabber& operator=(const Grabber&) = delete;

  /// The next frame, or Stalled after params.timeout_s without one (the message says whether libfreenect's
  /// event loop ended: unplugged device, end of a fakenect recording), or Stopped after stop().
  ReadResult read();
  /// Stops streaming and closes the device: joins the event loop (it returns every 100 ms at most), stops
  /// both streams, closes the device and shuts libfreenect down. Idempotent, and safe from several threads:
  /// every caller returns once the device is closed. Frames already queued are still returned by read()
  /// before it reports Stopped.
  void stop();
  GrabberStats stats() const;
  const GrabberParams& params() const { return params_; }

  /// The device's factory registration, looked up at run time (dlsym of freenect_copy_registration and
  /// freenect_destroy_registration, so that one binary runs on the real libfreenect and on fakenect, which
  /// exports neither); null if the loaded libfreenect lacks them or the data it returned is implausible.
  std::shared_ptr<const DeviceRegistration> deviceRegistration() const { return registration_; }
  /// One line saying which registration the device offers and why: "device registration from
  /// freenect_copy_registration in <library> (...)" or "no device registration: ...; using the documented
  /// default intrinsics and extrinsics (docs/kinect.md)".
  const std::string& registrationInfo() const { return registration_info_; }
  /// KinectCalibration::fromDevice(deviceRegistration()) if there is one, else the documented defaults. A
  /// caller with a proper calibration of this device should use that instead (docs/kinect.md, precedence).
  KinectCalibration calibration() const;

  struct State;

 private:
  GrabberParams params_;
  std::shared_ptr<State> state_;
  void* ctx_ = nullptr;  // freenect_context*, freenect_device* (libfreenect stays out of this header)
  void* dev_ = nullptr;
  std::thread loop_;
  std::shared_ptr<const DeviceRegistration> registration_;
  std::string registration_info_;
};

}  // namespace demoseg::kinect
