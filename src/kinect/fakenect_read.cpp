// Reading and validating fakenect recordings (fakenect.hpp). Kept apart from the writer so that the fuzz
// build (tests/fuzz) compiles the reader alone, without libfreenect.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "demoseg/core/error.hpp"
#include "demoseg/kinect/fakenect.hpp"

namespace fs = std::filesystem;

namespace demoseg::kinect {
namespace {

constexpr std::size_t kPixels = static_cast<std::size_t>(kWidth) * kHeight;

const char* extensionFor(char type) { return type == 'd' ? ".pgm" : type == 'r' ? ".ppm" : ".dump"; }

// "d-1000.533333-2000000.pgm" -> entry; throws with `where` for anything fakenect would misread.
FakenectEntry parseName(const std::string& name, const std::string& where) {
  for (unsigned char c : name) {
    if (c < 0x21 || c > 0x7e) throw IoError(where + ": file name holds a space or a non-printable character");
  }
  if (name.find('/') != std::string::npos || name == "." || name == "..") {
    throw IoError(where + ": '" + name + "' is not a plain file name in the recording folder");
  }
  if (name.size() < 7 || (name[0] != 'd' && name[0] != 'r' && name[0] != 'a') || name[1] != '-') {
    throw IoError(where + ": '" + name + "' is not a fakenect file name (d-, r- or a-<seconds>-<timestamp>.<ext>)");
  }
  FakenectEntry e;
  e.type = name[0];
  const std::string ext = extensionFor(e.type);
  if (name.size() <= ext.size() + 2 || name.compare(name.size() - ext.size(), ext.size(), ext) != 0) {
    throw IoError(where + ": '" + name + "' should end in " + ext);
  }
  const std::string body = name.substr(2, name.size() - 2 - ext.size());  // "<seconds>-<ticks>"
  const std::size_t dash = body.rfind('-');
  if (dash == std::string::npos || dash == 0 || dash + 1 == body.size()) {
    throw IoError(where + ": '" + name + "' has no <seconds>-<timestamp> part");
  }
  const std::string secs = body.substr(0, dash), ticks = body.substr(dash + 1);
  if (secs.find_first_not_of("0123456789.") != std::string::npos || secs.find('.') != secs.rfind('.') ||
      secs.front() == '.') {
    throw IoError(where + ": '" + name + "': recording time '" + secs + "' is not a non-negative decimal number");
  }
  e.seconds = std::strtod(secs.c_str(), nullptr);
  if (!std::isfinite(e.seconds)) throw IoError(where + ": '" + name + "': recording time is not finite");
  if (ticks.empty() || ticks.size() > 10 || ticks.find_first_not_of("0123456789") != std::string::npos ||
      std::strtoull(ticks.c_str(), nullptr, 10) > 0xffffffffull) {
    throw IoError(where + ": '" + name + "': device timestamp '" + ticks + "' is not a 32-bit unsigned number");
  }
  e.ticks = static_cast<std::uint32_t>(std::strtoull(ticks.c_str(), nullptr, 10));
  return e;
}

std::string readAll(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw IoError(path + ": missing, or not a regular file");
  const auto size = fs::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read its size (" + ec.message() + ")");
  if (size > max_bytes) {
    throw IoError(path + ": " + std::to_string(size) + " bytes, more than the " + std::to_string(max_bytes) +
                  " a fakenect file of its kind can hold");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open");
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(path + ": read error");
  return s;
}

// The frame's bytes after its one-line header (fakenect skips exactly one line).
std::string framePayload(const std::string& path, const std::string& header, std::size_t bytes) {
  const std::string s = readAll(path, header.size() + bytes);
  if (s.compare(0, header.size(), header) != 0) {
    std::string got = s.substr(0, std::min<std::size_t>(s.find('\n'), 24));
    for (char& c : got) {
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) c = '?';
    }
    std::string want = header.substr(0, header.size() - 1);
    throw IoError(path + ": header is not \"" + want + "\" on one line (got \"" + got +
                  "\"); fakenect replays 640x480 frames only");
  }
  if (s.size() != header.size() + bytes) {
    throw IoError(path + ": truncated frame: " + std::to_string(s.size() - header.size()) + " bytes after the header, " +
                  std::to_string(bytes) + " expected");
  }
  return s.substr(header.size());
}

}  // namespace

std::vector<FakenectEntry> readFakenectIndex(const std::string& folder) {
  const std::string index = (fs::path(folder) / "INDEX.txt").string();
  const std::string text = readAll(index, std::size_t{64} << 20);
  std::vector<FakenectEntry> out;
  std::size_t line_no = 0, pos = 0;
  bool depth = false;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = index + ":" + std::to_string(line_no);
    if (line.empty()) throw IoError(where + ": empty line (fakenect would try to open the folder itself)");
    FakenectEntry e = parseName(line, where);
    if (!out.empty()) {
      const double gap = e.seconds - out.back().seconds;
      if (gap < 0) {
        throw IoError(where + ": recording time " + std::to_string(e.seconds) + " s is before the previous line's " +
                      std::to_string(out.back().seconds) + " s");
      }
      if (gap > kFakenectMaxGapS) {
        throw IoError(where + ": recording time jumps by " + std::to_string(gap) +
                      " s (fakenect would pause the replay that long; at most " +
                      std::to_string(static_cast<int>(kFakenectMaxGapS)) + " s)");
      }
    }
    depth = depth || e.type == 'd';
    e.file = (fs::path(folder) / line).string();
    out.push_back(std::move(e));
  }
  if (!depth) throw IoError(index + ": lists no depth frame (d-*.pgm)");
  return out;
}

std::vector<std::uint16_t> readFakenectDepth(const std::string& path) {
  const std::string b = framePayload(path, "P5 640 480 65535\n", kPixels * 2);
  std::vector<std::uint16_t> raw(kPixels);
  for (std::size_t i = 0; i < kPixels; ++i) {
    raw[i] = static_cast<std::uint16_t>(static_cast<unsigned char>(b[2 * i]) |
                                        (static_cast<unsigned char>(b[2 * i + 1]) << 8));
    if (raw[i] > DepthModel::kNoReading) {
      throw IoError(path + ": pixel (" + std::to_string(i % kWidth) + ", " + std::to_string(i / kWidth) +
                    ") holds " + std::to_string(raw[i]) + ", not an 11-bit raw depth (0..2047; byte-swapped file?)");
    }
  }
  return raw;
}

std::vector<std::uint8_t> readFakenectRgb(const std::string& path) {
  const std::string b = framePayload(path, "P6 640 480 255\n", kPixels * 3);
  return std::vector<std::uint8_t>(b.begin(), b.end());
}

std::vector<FakenectEntry> checkFakenectRecording(const std::string& folder) {
  auto entries = readFakenectIndex(folder);
  for (const auto& e : entries) {
    if (e.type == 'd') readFakenectDepth(e.file);
    else if (e.type == 'r') readFakenectRgb(e.file);
    else if (readAll(e.file, kFakenectTiltStateBytes).size() != kFakenectTiltStateBytes) {
      throw IoError(e.file + ": an accelerometer dump must be " + std::to_string(kFakenectTiltStateBytes) +
                    " bytes (freenect_raw_tilt_state)");
    }
  }
  return entries;
}

}  // namespace demoseg::kinect
