// libFuzzer target: a fakenect recording through checkFakenectRecording. The input is the recording packed
// in one buffer: INDEX.txt, then the listed files' contents in INDEX order, separated by "\n--\n". A part
// "#D" + two bytes stands for a whole 640x480 depth frame filled with that little-endian value, "#R" for a
// whole RGB frame (frames are far larger than libFuzzer's inputs, and the readers' size checks are exact).
#include <string_view>
#include <vector>

#include "demoseg/core/error.hpp"
#include "demoseg/kinect/fakenect.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fs = std::filesystem;
  namespace fz = demoseg::fuzz;
  const fs::path dir = fz::scratch() / "rec";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> parts;
  for (std::size_t pos = 0;;) {
    const std::size_t sep = in.find("\n--\n", pos);
    parts.push_back(in.substr(pos, sep == std::string_view::npos ? std::string_view::npos : sep - pos));
    if (sep == std::string_view::npos) break;
    pos = sep + 4;
  }
  fz::writeBytes(dir / "INDEX.txt", reinterpret_cast<const std::uint8_t*>(parts[0].data()), parts[0].size());
  // The listed names that are safe to create here get the following parts as contents.
  std::size_t next = 1, pos = 0;
  while (pos < parts[0].size() && next < parts.size()) {
    std::size_t nl = parts[0].find('\n', pos);
    if (nl == std::string_view::npos) nl = parts[0].size();
    const std::string name(parts[0].substr(pos, nl - pos));
    pos = nl + 1;
    if (name.empty() || name.size() > 200 || name == "." || name == ".." || name == "INDEX.txt" ||
        name.find_first_of(std::string("/\0\r", 3)) != std::string::npos)
      continue;
    const std::string_view body = parts[next++];
    std::string bytes;
    if (body.size() == 4 && body.substr(0, 2) == "#D") {
      bytes = "P5 640 480 65535\n";
      for (int i = 0; i < 640 * 480; ++i) bytes.append(body.substr(2, 2));
    } else if (body == "#R") {
      bytes = "P6 640 480 255\n" + std::string(640 * 480 * 3, '\x7f');
    } else {
      bytes = std::string(body);
    }
    fz::writeBytes(dir / name, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  try {
    const auto entries = demoseg::kinect::checkFakenectRecording(dir.string());
    if (entries.empty()) std::abort();
  } catch (const demoseg::Error&) {
  }
  return 0;
}
