// PCL's PCD/PLY readers print to the console and, on some damaged files, return a short or garbage cloud
// with success. So the file's structure is checked first (header, declared size against the bytes present),
// then PCL parses it into a PCLPointCloud2 whose fields we check before converting to PointT.
#include "demoseg/io/cloud_io.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include "demoseg/core/error.hpp"
#include "demoseg/io/text.hpp"

namespace fs = std::filesystem;

namespace demoseg::io {
namespace {

std::string lowerExtension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

// A non-negative integer no larger than `max` (checked before any conversion: a cast of a huge or NaN double
// to an integer is undefined behaviour).
std::uint64_t toCount(const std::string& field, const std::string& where, double max = 4294967295.0) {
  const double v = parseDouble(field, where);
  if (!(v >= 0 && v <= max) || v != std::floor(v)) {
    throw IoError(where + ": '" + field + "' is not a valid count (an integer from 0 to " +
                  std::to_string(static_cast<std::uint64_t>(max)) + ")");
  }
  return static_cast<std::uint64_t>(v);
}

// a * b, or an IoError naming `what` if the product does not fit in 64 bits.
std::uint64_t checkedMul(std::uint64_t a, std::uint64_t b, const std::string& what) {
  if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) throw IoError(what + " overflows");
  return a * b;
}

// LZF (PCD binary_compressed) encodes at best 264 bytes in a 3-byte back-reference.
constexpr std::uint64_t kLzfMaxRatio = 88;
// Largest cloud demoseg reads: 2^28 points (a Kinect frame is 307200).
constexpr double kMaxPoints = 268435456.0;

// A PCD header line as PCL 1.13's readHeader splits it: on spaces, tabs and carriage returns only (a comma is
// part of a token), so that both readers see the same lines. A line it does not recognise ends PCL's header
// (a "," line before FIELDS made it dereference a null pointer: fuzz_pcd).
std::vector<std::string> pcdHeaderFields(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f') {
      if (!cur.empty()) out.push_back(std::move(cur));
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  if (!cur.empty()) out.push_back(std::move(cur));
  return out;
}

// PCL 1.13's readHeader does not stop at DATA: it goes on reading lines (skipping comments) while they start
// with a header keyword, so binary data that happens to begin with "COLUMNS" or "SIZE" is parsed as more
// header (fuzz_pcd: SEGV, use-after-free, std::length_error inside PCL). Such a file is rejected; real data
// starts with a coordinate, which no keyword matches.
void checkAfterData(std::ifstream& in, std::uint64_t header_end, const std::string& path, std::size_t data_line) {
  static const char* const kKeys[] = {"VERSION", "FIELDS", "COLUMNS", "SIZE", "TYPE", "COUNT",
                                      "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  std::string line;
  std::size_t n = data_line;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const auto f = pcdHeaderFields(line);
    if (f.empty()) break;
    if (f[0][0] == '#') continue;
    for (const char* k : kKeys) {
      if (f[0].compare(0, std::strlen(k), k) == 0) {
        throw IoError(path + ":" + std::to_string(n) + ": the data after the DATA line starts with '" + k +
                      "', which PCL's reader takes for another header line (corrupt file?)");
      }
    }
    break;
  }
  in.clear();
  in.seekg(static_cast<std::streamoff>(header_end));
}

// Validates a PCD file's header (the field declarations PCL's reader trusts) and that its body is as long as
// the header says. PCL 1.13 dereferences a null pointer on a header without FIELDS, and its converter reads
// past the data of a short body.
void checkPcd(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::uint64_t file_size = fs::file_size(path);
  std::string line;
  std::vector<std::string> names, types;
  std::vector<std::uint64_t> sizes, counts;
  std::uint64_t points = 0, width = 0, height = 0;
  bool have_points = false, have_width = false, have_height = false, have_fields = false, have_sizes = false,
       have_types = false, have_counts = false;
  std::string data;
  std::size_t line_no = 0;
  auto once = [&](bool& seen, const std::string& key, const std::string& where) {
    if (seen) throw IoError(where + ": PCD header has a second " + key + " line");
    seen = true;
  };
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no);
    if (line.empty()) continue;
    const auto f = pcdHeaderFields(line);
    if (f.empty()) {
      throw IoError(where + ": blank PCD header line holding only white space (PCL ends the header there)");
    }
    if (f[0][0] == '#') continue;
    const std::string& key = f[0];
    if (key == "FIELDS") {
      once(have_fields, key, where);
      names.assign(f.begin() + 1, f.end());
    } else if (key == "SIZE") {
      once(have_sizes, key, where);
      for (std::size_t i = 1; i < f.size(); ++i) {
        sizes.push_back(toCount(f[i], where, 8));
        if (sizes.back() != 1 && sizes.back() != 2 && sizes.back() != 4 && sizes.back() != 8)
          throw IoError(where + ": PCD SIZE '" + f[i] + "' is not 1, 2, 4 or 8 bytes");
      }
    } else if (key == "TYPE") {
      once(have_types, key, where);
      for (std::size_t i = 1; i < f.size(); ++i) {
        if (f[i] != "I" && f[i] != "U" && f[i] != "F") throw IoError(where + ": PCD TYPE '" + f[i] + "' is not I, U or F");
        types.push_back(f[i]);
      }
    } else if (key == "COUNT") {
      once(have_counts, key, where);
      for (std::size_t i = 1; i < f.size(); ++i) {
        counts.push_back(toCount(f[i], where, 65536));
        if (counts.back() == 0) throw IoError(where + ": PCD COUNT must be at least 1");
      }
    } else if (key == "WIDTH") {
      once(have_width, key, where);
      if (f.size() != 2) throw IoError(where + ": WIDTH needs one value");
      width = toCount(f[1], where, kMaxPoints);
    } else if (key == "HEIGHT") {
      once(have_height, key, where);
      if (f.size() != 2) throw IoError(where + ": HEIGHT needs one value");
      height = toCount(f[1], where, kMaxPoints);
    } else if (key == "POINTS") {
      once(have_points, key, where);
      if (f.size() != 2) throw IoError(where + ": POINTS needs one value");
      points = toCount(f[1], where, kMaxPoints);
    } else if (key == "DATA") {
      if (f.size() != 2) throw IoError(where + ": DATA needs one of ascii, binary, binary_compressed");
      data = f[1];
      break;
    } else if (key == "COLUMNS") {  // PCD 0.6's name of FIELDS, which PCL still reads
      once(have_fields, key, where);
      names.assign(f.begin() + 1, f.end());
    } else if (key != "VERSION" && key != "VIEWPOINT") {
      if (!have_fields && !have_sizes && !have_types && !have_width && !have_height && !have_points) {
        throw IoError(where + ": not a PCD file (a PCD header has VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, "
                              "VIEWPOINT, POINTS and DATA lines; this line starts with '" + key + "')");
      }
      throw IoError(where + ": unknown PCD header line '" + key + "'");
    }
  }
  if (data.empty()) throw IoError(path + ": not a PCD file, or its header is truncated (no DATA line)");
  if (!have_fields || names.empty()) throw IoError(path + ": PCD header has no FIELDS line (or it names no field)");
  if (!have_sizes) throw IoError(path + ": PCD header has no SIZE line");
  if (!have_types) throw IoError(path + ": PCD header has no TYPE line");
  if (!have_width || !have_height) throw IoError(path + ": PCD header needs WIDTH and HEIGHT lines");
  if (!have_counts) counts.assign(names.size(), 1);
  if (sizes.size() != names.size() || types.size() != names.size() || counts.size() != names.size()) {
    throw IoError(path + ": PCD header declares " + std::to_string(names.size()) + " FIELDS but " +
                  std::to_string(sizes.size()) + " SIZE, " + std::to_string(types.size()) + " TYPE and " +
                  std::to_string(counts.size()) + " COUNT values");
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (types[i] == "F" && sizes[i] != 4 && sizes[i] != 8)
      throw IoError(path + ": PCD field '" + names[i] + "' is a float of " + std::to_string(sizes[i]) + " bytes (4 or 8)");
  }
  if (!have_points) throw IoError(path + ": PCD header has no POINTS line (PCL requires it)");
  const std::uint64_t wh = checkedMul(width, height, path + ": PCD WIDTH x HEIGHT");
  if (wh != points) {
    throw IoError(path + ": PCD header WIDTH x HEIGHT (" + std::to_string(width) + "x" + std::to_string(height) +
                  ") differs from POINTS " + std::to_string(points));
  }
  std::uint64_t point_bytes = 0;
  for (std::size_t i = 0; i < sizes.size(); ++i) point_bytes += sizes[i] * counts[i];
  if (point_bytes > 0xffffffffull) throw IoError(path + ": PCD point of " + std::to_string(point_bytes) + " bytes is too large");
  const std::uint64_t need = checkedMul(points, point_bytes, path + ": PCD data size");
  const std::uint64_t header_end = static_cast<std::uint64_t>(in.tellg());
  checkAfterData(in, header_end, path, line_no);
  if (data == "binary") {
    if (file_size < header_end + need) {
      throw IoError(path + ": truncated PCD: " + std::to_string(points) + " points need " + std::to_string(need) +
                    " bytes of data, the file has " + std::to_string(file_size - header_end));
    }
  } else if (data == "binary_compressed") {
    std::uint32_t sz[2] = {0, 0};
    in.read(reinterpret_cast<char*>(sz), sizeof(sz));
    if (!in) throw IoError(path + ": truncated PCD: binary_compressed data has no size words");
    if (sz[1] != need) {
      throw IoError(path + ": corrupt PCD: uncompressed size " + std::to_string(sz[1]) + " differs from the " +
                    std::to_string(need) + " bytes the header declares");
    }
    if (file_size < header_end + 8 + sz[0]) {
      throw IoError(path + ": truncated PCD: compressed data is " + std::to_string(sz[0]) + " bytes, the file has " +
                    std::to_string(file_size - header_end - 8));
    }
    if (need > 0 && (sz[0] == 0 || sz[1] > kLzfMaxRatio * static_cast<std::uint64_t>(sz[0]))) {
      throw IoError(path + ": corrupt PCD: " + std::to_string(sz[0]) + " compressed bytes cannot hold " +
                    std::to_string(sz[1]) + " (LZF compresses at most " + std::to_string(kLzfMaxRatio) + ":1)");
    }
  } else if (data == "ascii") {
    std::uint64_t rows = 0;
    std::uint64_t values = 0;
    for (std::size_t i = 0; i < counts.size(); ++i) values += counts[i];
    while (rows < points && std::getline(in, line)) {
      const auto fields = pcdHeaderFields(line);
      if (fields.empty()) continue;
      ++rows;
      if (fields.size() != values) {
        throw IoError(path + ": PCD ascii point " + std::to_string(rows - 1) + " has " + std::to_string(fields.size()) +
                      " values, the header declares " + std::to_string(values));
      }
    }
    if (rows < points) {
      throw IoError(path + ": truncated PCD: header declares " + std::to_string(points) + " points, the file has " +
                    std::to_string(rows) + " rows");
    }
  } else {
    throw IoError(path + ": unknown PCD DATA type '" + data + "'");
  }
}

std::uint64_t plyTypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

bool plyIntegerType(const std::string& t) { return plyTypeSize(t) != 0 && t.rfind("float", 0) != 0 && t != "double"; }

// PCL packs uchar colours into one 4-byte "rgb" field: "red" reserves it, "blue" writes it and steps past it,
// "alpha" rewrites it in place. A "blue" or "green" with no "red" before it (or "alpha" with no colour)
// writes past the end of the vertex (assert in vertexScalarPropertyCallback, fuzz_ply), and a colour
// triple split by other properties or out of order reads garbage. So colours are only let through as the
// consecutive triple red, green, blue (or diffuse_red, diffuse_green, diffuse_blue), alpha anywhere after it.
void checkPlyColourLayout(const std::string& path, const std::vector<std::string>& names,
                          const std::vector<std::string>& types) {
  const auto uchar = [&](std::size_t i) { return types[i] == "uchar" || types[i] == "uint8"; };
  const auto find = [&](const std::string& n) {
    const auto it = std::find(names.begin(), names.end(), n);
    return it == names.end() ? names.size() : static_cast<std::size_t>(it - names.begin());
  };
  std::size_t rgb_at = names.size();
  for (const std::string prefix : {"", "diffuse_"}) {
    const std::size_t r = find(prefix + "red"), g = find(prefix + "green"), b = find(prefix + "blue");
    const bool any = (r < names.size() && uchar(r)) || (g < names.size() && uchar(g)) || (b < names.size() && uchar(b));
    if (!any) continue;
    if (rgb_at < names.size()) {
      throw IoError(path + ": PLY vertex has both red/green/blue and diffuse_red/green/blue colours");
    }
    const bool triple = r < names.size() && g == r + 1 && b == r + 2 && b < names.size();
    if (!triple || !uchar(r) || !uchar(g) || !uchar(b)) {
      throw IoError(path + ": PLY vertex colours must be the consecutive uchar properties " + prefix + "red, " +
                    prefix + "green, " + prefix + "blue (PCL packs them into one rgb field)");
    }
    rgb_at = r;
  }
  const std::size_t a = find("alpha");
  if (a < names.size() && (rgb_at == names.size() || a < rgb_at)) {
    throw IoError(path + ": PLY vertex 'alpha' needs the red, green, blue properties before it");
  }
}

// Validates a PLY header strictly and that the vertex data fits in the file. PCL 1.13's PLY parser asserts
// (abort(), which nothing can catch) or reads garbage on header lines it half understands: a mangled property
// line, a stray line between properties, a colour of an unexpected type (fuzz_ply). So only the layout PCL
// handles is let through: "ply", one format line, comments, elements with scalar or list properties of known
// types, end_header; the vertex element first, with float x, y, z, no list, and colours as uchar.
void checkPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::uint64_t file_size = fs::file_size(path);
  std::string line;
  if (!std::getline(in, line) || (line != "ply" && line != "ply\r")) {
    throw IoError(path + ": not a PLY file (the first line is not 'ply')");
  }
  std::string format;
  struct Element {
    std::string name;
    std::uint64_t count = 0, bytes = 0;
    bool has_list = false;
    std::vector<std::string> names, types;
  };
  std::vector<Element> elements;
  bool ended = false;
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no);
    const auto f = pcdHeaderFields(line);
    if (f.empty()) throw IoError(where + ": blank PLY header line");
    const std::string& key = f[0];
    if (key == "end_header" && f.size() == 1) {
      ended = true;
      break;
    }
    if (key == "comment" || key == "obj_info") continue;
    for (const auto& token : f) {
      for (unsigned char c : token) {
        if (!std::isalnum(c) && c != '_' && c != '.' && c != '-') {
          // A NUL inside "red\0\0..." made PCL's parser take the element's layout apart (assert, fuzz_ply).
          throw IoError(where + ": PLY header token holds a byte (" + std::to_string(c) +
                        ") other than letters, digits, '_', '.' and '-'");
        }
      }
    }
    if (key == "format") {
      if (!format.empty()) throw IoError(where + ": a second PLY format line");
      if (!elements.empty()) throw IoError(where + ": the PLY format line must come before the elements");
      if (f.size() != 3 || (f[1] != "ascii" && f[1] != "binary_little_endian" && f[1] != "binary_big_endian") ||
          f[2] != "1.0") {
        throw IoError(where + ": PLY format must be 'format ascii|binary_little_endian|binary_big_endian 1.0'");
      }
      format = f[1];
    } else if (key == "element") {
      if (f.size() != 3) throw IoError(where + ": PLY element line must be 'element NAME COUNT'");
      for (const auto& e : elements) {
        if (e.name == f[1]) throw IoError(where + ": a second PLY element '" + f[1] + "'");
      }
      Element e;
      e.name = f[1];
      e.count = toCount(f[2], where, kMaxPoints);
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) throw IoError(where + ": PLY property before any element");
      Element& e = elements.back();
      std::string name, type;
      if (f.size() == 5 && f[1] == "list") {
        if (!plyIntegerType(f[2]) || plyTypeSize(f[3]) == 0) {
          throw IoError(where + ": PLY list property needs an integer count type and a known item type");
        }
        e.has_list = true;
        name = f[4];
        type = "list";
      } else if (f.size() == 3) {
        if (plyTypeSize(f[1]) == 0) throw IoError(where + ": unknown PLY property type '" + f[1] + "'");
        e.bytes += plyTypeSize(f[1]);
        name = f[2];
        type = f[1];
      } else {
        throw IoError(where + ": PLY property line must be 'property TYPE NAME' or 'property list TYPE TYPE NAME'");
      }
      if (std::find(e.names.begin(), e.names.end(), name) != e.names.end()) {
        throw IoError(where + ": a second PLY property '" + name + "' in element '" + e.name + "'");
      }
      e.names.push_back(name);
      e.types.push_back(type);
    } else {
      throw IoError(where + ": unknown PLY header line '" + key + "'");
    }
  }
  if (!ended) throw IoError(path + ": PLY header is truncated (no end_header)");
  if (format.empty()) throw IoError(path + ": PLY header has no format line");
  if (elements.empty() || elements.front().name != "vertex") {
    throw IoError(path + ": the first PLY element must be 'vertex' (demoseg reads point clouds)");
  }
  const Element& v = elements.front();
  if (v.has_list) throw IoError(path + ": PLY vertex element has a list property (not a point cloud)");
  for (const char* axis : {"x", "y", "z"}) {
    const auto it = std::find(v.names.begin(), v.names.end(), axis);
    if (it == v.names.end()) throw IoError(path + ": the cloud has no '" + axis + "' field");
    const std::string& t = v.types[static_cast<std::size_t>(it - v.names.begin())];
    if (t != "float" && t != "float32") {
      throw IoError(path + ": PLY vertex '" + axis + "' is " + t + ", demoseg reads float x, y, z");
    }
  }
  for (std::size_t i = 0; i < v.names.size(); ++i) {
    const std::string& n = v.names[i];
    if ((n == "red" || n == "green" || n == "blue" || n == "alpha") && v.types[i] != "uchar" && v.types[i] != "uint8") {
      throw IoError(path + ": PLY vertex colour '" + n + "' is " + v.types[i] + ", expected uchar");
    }
  }
  checkPlyColourLayout(path, v.names, v.types);
  const std::uint64_t header_end = static_cast<std::uint64_t>(in.tellg());
  if (format == "ascii") {
    std::uint64_t rows = 0;
    while (rows < v.count && std::getline(in, line)) {
      const auto fields = pcdHeaderFields(line);
      if (fields.empty()) continue;
      ++rows;
      if (fields.size() != v.names.size()) {
        throw IoError(path + ": PLY ascii vertex " + std::to_string(rows - 1) + " has " + std::to_string(fields.size()) +
                      " values, the header declares " + std::to_string(v.names.size()));
      }
    }
    if (rows < v.count) {
      throw IoError(path + ": truncated PLY: " + std::to_string(v.count) + " vertices declared, " +
                    std::to_string(rows) + " present");
    }
  } else {
    const std::uint64_t need = checkedMul(v.count, v.bytes, path + ": PLY vertex data size");
    if (file_size < header_end + need) {
      throw IoError(path + ": truncated PLY: " + std::to_string(v.count) + " vertices need " + std::to_string(need) +
                    " bytes, the file has " + std::to_string(file_size - header_end));
    }
  }
}

// What pcl::fromPCLPointCloud2 trusts in the blob PCL's reader returns: every field inside the point, every
// row inside the data. Checked so that a file PCL parsed into an inconsistent blob fails here with a message
// rather than by reading out of bounds in the conversion.
void checkBlob(const pcl::PCLPointCloud2& blob, const std::string& path) {
  const std::uint64_t w = blob.width, h = blob.height, step = blob.point_step, row = blob.row_step;
  for (const char* name : {"x", "y", "z"}) {
    const int i = pcl::getFieldIndex(blob, name);
    if (i < 0) throw IoError(path + ": the cloud has no '" + name + "' field");
    const auto& f = blob.fields[static_cast<std::size_t>(i)];
    if (f.datatype != pcl::PCLPointField::FLOAT32 || f.count != 1) {
      throw IoError(path + ": the cloud's '" + name + "' field is not one 32-bit float (demoseg reads float x, y, z)");
    }
  }
  for (const auto& f : blob.fields) {
    const std::uint64_t bytes = static_cast<std::uint64_t>(pcl::getFieldSize(f.datatype)) * f.count;
    if (bytes == 0 || static_cast<std::uint64_t>(f.offset) + bytes > step) {
      throw IoError(path + ": field '" + f.name + "' (offset " + std::to_string(f.offset) + ", " + std::to_string(bytes) +
                    " bytes) does not fit in a point of " + std::to_string(step) + " bytes");
    }
  }
  if (w == 0 || h == 0) return;
  if (row < w * step || blob.data.size() != h * row) {  // the single-copy path copies all of data
    throw IoError(path + ": PCL returned " + std::to_string(blob.data.size()) + " bytes for " + std::to_string(w) +
                  "x" + std::to_string(h) + " points of " + std::to_string(step) + " bytes (truncated or corrupt file)");
  }
}

}  // namespace

template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr loadCloud(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw IoError(path + ": no such file");
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw IoError(path + ": cannot open (permission denied?)");
  }
  const std::string ext = lowerExtension(path);
  const auto verbosity = pcl::console::getVerbosityLevel();
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // we report errors ourselves
  pcl::PCLPointCloud2 blob;
  int rc = -1;
  try {
    if (ext == ".pcd") {
      checkPcd(path);
      rc = pcl::io::loadPCDFile(path, blob);
    } else if (ext == ".ply") {
      checkPly(path);
      rc = pcl::io::loadPLYFile(path, blob);
    } else {
      throw IoError(path + ": unknown point-cloud format '" + ext + "' (expected .pcd or .ply)");
    }
  } catch (...) {
    pcl::console::setVerbosityLevel(verbosity);
    throw;
  }
  pcl::console::setVerbosityLevel(verbosity);
  if (rc < 0) throw IoError(path + ": PCL could not parse the file (error " + std::to_string(rc) + ")");
  checkBlob(blob, path);
  auto cloud = pcl::make_shared<pcl::PointCloud<PointT>>();
  if (blob.width == 0 || blob.height == 0) {  // fromPCLPointCloud2 would take &cloud[0] of an empty cloud
    cloud->width = blob.width;
    cloud->height = blob.height;
    return cloud;
  }
  pcl::fromPCLPointCloud2(blob, *cloud);
  return cloud;
}

template <typename PointT>
void saveCloud(const std::string& path, const pcl::PointCloud<PointT>& cloud) {
  const std::string ext = lowerExtension(path);
  int rc = -1;
  if (ext == ".pcd") rc = pcl::io::savePCDFileBinary(path, cloud);
  else if (ext == ".ply") rc = pcl::io::savePLYFileBinary(path, cloud);
  else throw IoError(path + ": unknown point-cloud format '" + ext + "' (expected .pcd or .ply)");
  if (rc < 0) throw OutputError(path + ": cannot write point cloud");
}

template pcl::PointCloud<pcl::PointXYZ>::Ptr loadCloud<pcl::PointXYZ>(const std::string&);
template pcl::PointCloud<pcl::PointXYZRGB>::Ptr loadCloud<pcl::PointXYZRGB>(const std::string&);
template void saveCloud<pcl::PointXYZ>(const std::string&, const pcl::PointCloud<pcl::PointXYZ>&);
template void saveCloud<pcl::PointXYZRGB>(const std::string&, const pcl::PointCloud<pcl::PointXYZRGB>&);

}  // namespace demoseg::io
