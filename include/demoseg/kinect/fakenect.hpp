#pragma once
// Writing fakenect recordings (libfreenect's fakenect/record.c format) from a dataset folder, so that a
// dataset replays through the real libfreenect API: run a program with FAKENECT_PATH=DIR and
// LD_LIBRARY_PATH=<libdir>/fakenect (what libfreenect's `fakenect DIR program` wrapper does).
//
// A recording is a folder with INDEX.txt, one file name a line in replay order, and one file per line:
//   d-<seconds>-<timestamp>.pgm   "P5 640 480 65535\n" + 640*480 uint16 raw 11-bit values, little-endian
//   r-<seconds>-<timestamp>.ppm   "P6 640 480 255\n" + 640*480*3 RGB bytes (what the RGB camera sees)
//   a-<seconds>-<timestamp>.dump  a freenect_raw_tilt_state (12 bytes)
// <seconds> ("%f") is the host time when the frame was recorded; fakenect sleeps between lines to replay
// those intervals. <timestamp> ("%u") is the device's frame timestamp.
#include <cstdint>
#include <string>
#include <vector>

#include "demoseg/io/dataset.hpp"
#include "demoseg/kinect/calibration.hpp"

namespace demoseg::kinect {

constexpr std::size_t kFakenectTiltStateBytes = 12;  ///< sizeof(freenect_raw_tilt_state) in libfreenect 0.5

struct FakenectExportParams {
  double fps = 30.0;                        ///< frame k is recorded at start_s + lead_in_s + k / fps
  double start_s = 1000.0;                  ///< host time of the first (accelerometer) line
  /// Two accelerometer lines this far apart precede the first frame. fakenect sleeps while replaying the
  /// second one, which gives both of a reader's streams (depth, video) the time to start: otherwise the
  /// first frame of the stream started second is replayed before anyone listens, and is lost.
  double lead_in_s = 0.5;
  std::uint32_t ticks_per_frame = 2000000;  ///< device timestamp step (the Kinect's clock counts ~60 MHz)
  std::uint32_t first_ticks = 2000000;
};

struct FakenectExportResult {
  std::size_t frames = 0;
  double duration_s = 0;        ///< replay time of the whole recording
  std::size_t unrepresentable = 0;  ///< depth readings outside the 11-bit range, written as 2047
};

/// Writes every frame of `ds` (depth, and rgb when the dataset has it; black otherwise) into `folder`
/// (created; an existing INDEX.txt there is an error unless `overwrite`). The depth camera of the recording
/// is the dataset's camera (calib.depth should be ds.camera(): use KinectCalibration::withDepthCamera()).
/// Throws IoError / ParameterError naming the file or value.
FakenectExportResult exportFakenect(const io::Dataset& ds, const std::string& folder, const KinectCalibration& calib,
                                    const FakenectExportParams& params = {}, bool overwrite = false);

/// fakenect's file names: "d-1000.533333-2000000.pgm" ("%c-%f-%u.<ext>", record.c's format).
std::string fakenectFileName(char type, double seconds, std::uint32_t ticks);

// ---- reading ------------------------------------------------------------------------------------------
// libfreenect's fakenect trusts a recording completely: it exit()s the process on a file it cannot open or
// read, copies a fixed 640x480 frame out of whatever the file holds (reading past a short file's end), skips
// only the first header line, and sleeps for every gap between recorded times (a damaged time stalls the
// replay for hours). checkFakenectRecording() validates a recording as fakenect will read it, so that a bad
// one fails with a message instead (the tool calls it before replaying; docs/kinect.md).

/// One line of INDEX.txt.
struct FakenectEntry {
  char type = 0;            ///< 'd' depth, 'r' RGB, 'a' accelerometer
  double seconds = 0;       ///< host time of recording
  std::uint32_t ticks = 0;  ///< the device's timestamp
  std::string file;         ///< path of the listed file (folder / name)
};

/// The longest pause between two consecutive recorded times a recording may ask fakenect to sleep, seconds.
constexpr double kFakenectMaxGapS = 60.0;

/// Parses FOLDER/INDEX.txt: each line a plain file name (no directory part) "<t>-<seconds>-<ticks>.<ext>"
/// with t in {d, r, a} and the extension that goes with it (pgm, ppm, dump), finite non-negative seconds that
/// never decrease nor jump by more than kFakenectMaxGapS, and at least one depth line. Files are not opened.
/// Throws IoError "FOLDER/INDEX.txt:LINE: problem".
std::vector<FakenectEntry> readFakenectIndex(const std::string& folder);
/// readFakenectIndex(), and every listed file checked: it exists, and a depth frame is exactly
/// "P5 640 480 65535\n" + 640*480*2 bytes, an RGB frame "P6 640 480 255\n" + 640*480*3 bytes, an accelerometer
/// dump kFakenectTiltStateBytes bytes. Throws IoError naming the file and the problem.
std::vector<FakenectEntry> checkFakenectRecording(const std::string& folder);
/// One depth frame file: 640*480 raw values (host order; the file is little-endian). Values above 2047 (not
/// 11-bit) are an error. Throws IoError naming the file.
std::vector<std::uint16_t> readFakenectDepth(const std::string& path);
/// One RGB frame file: 640*480*3 bytes. Throws IoError naming the file.
std::vector<std::uint8_t> readFakenectRgb(const std::string& path);

}  // namespace demoseg::kinect
