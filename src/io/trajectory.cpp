#include "demoseg/io/trajectory.hpp"

#include <cerrno>
#include <clocale>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "demoseg/core/error.hpp"
#include "demoseg/io/text.hpp"

namespace demoseg::io {

std::vector<StampedPose> readTumTrajectory(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open (" + std::strerror(errno) + ")");
  std::vector<StampedPose> out;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no);
    const auto fields = splitFields(line);
    if (fields.empty() || fields[0][0] == '#') continue;
    if (fields.size() != 8) {
      throw IoError(where + ": expected 8 fields \"timestamp tx ty tz qx qy qz qw\", got " +
                    std::to_string(fields.size()));
    }
    double v[8];
    for (int i = 0; i < 8; ++i) v[i] = parseDouble(fields[i], where);
    StampedPose p;
    p.timestamp = v[0];
    if (!std::isfinite(p.timestamp)) throw IoError(where + ": timestamp is not finite");
    try {
      p.pose = poseFromTum({v[1], v[2], v[3], v[4], v[5], v[6], v[7]}, where);
    } catch (const ParameterError& e) {
      throw IoError(e.what());
    }
    out.push_back(p);
  }
  if (in.bad()) throw IoError(path + ": read error");
  return out;
}

std::string formatTumLine(const StampedPose& p) {
  const auto v = poseToTum(p.pose);
  char buf[256];
  // snprintf with %f follows LC_NUMERIC; the library never changes the C locale, and "C" is the default.
  std::snprintf(buf, sizeof(buf), "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f", p.timestamp, v[0], v[1], v[2],
                v[3], v[4], v[5], v[6]);
  return buf;
}

void writeTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw OutputError(path + ": cannot create (" + std::strerror(errno) + ")");
  out << "# timestamp tx ty tz qx qy qz qw\n";
  for (const auto& p : poses) out << formatTumLine(p) << '\n';
  out.flush();
  if (!out) throw OutputError(path + ": write failed");
}

}  // namespace demoseg::io
