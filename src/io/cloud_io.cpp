// PCL's PCD/PLY readers print to the console and, on some damaged files, return a short or garbage cloud
// with success. So the file's structure is checked first (header, declared size against the bytes present),
// then PCL parses it into a PCLPointCloud2 whose fields we check before converting to PointT.
#include "demoseg/io/cloud_io.hpp"

#include <algorithm>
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

std::uint64_t toCount(const std::string& field, const std::string& where) {
  const double v = parseDouble(field, where);
  if (v < 0 || v != static_cast<double>(static_cast<std::uint64_t>(v)) || v > 1e10) {
    throw IoError(where + ": '" + field + "' is not a valid count");
  }
  return static_cast<std::uint64_t>(v);
}

// Validates a PCD file's header and that its body is as long as the header says.
void checkPcd(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::uint64_t file_size = fs::file_size(path);
  std::string line;
  std::vector<std::uint64_t> sizes, counts;
  std::uint64_t points = 0, width = 0, height = 0;
  bool have_points = false;
  std::string data;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no);
    const auto f = splitFields(line);
    if (f.empty() || f[0][0] == '#') continue;
    const std::string& key = f[0];
    if (key == "SIZE") for (std::size_t i = 1; i < f.size(); ++i) sizes.push_back(toCount(f[i], where));
    else if (key == "COUNT") for (std::size_t i = 1; i < f.size(); ++i) counts.push_back(toCount(f[i], where));
    else if (key == "WIDTH" && f.size() == 2) width = toCount(f[1], where);
    else if (key == "HEIGHT" && f.size() == 2) height = toCount(f[1], where);
    else if (key == "POINTS" && f.size() == 2) { points = toCount(f[1], where); have_points = true; }
    else if (key == "DATA") {
      if (f.size() != 2) throw IoError(where + ": DATA needs one of ascii, binary, binary_compressed");
      data = f[1];
      break;
    }
  }
  if (data.empty()) throw IoError(path + ": not a PCD file, or its header is truncated (no DATA line)");
  if (sizes.empty()) throw IoError(path + ": PCD header has no SIZE line");
  if (counts.empty()) counts.assign(sizes.size(), 1);
  if (counts.size() != sizes.size()) throw IoError(path + ": PCD header SIZE and COUNT have different lengths");
  if (!have_points) points = width * height;
  if (width * height != points) {
    throw IoError(path + ": PCD header WIDTH x HEIGHT (" + std::to_string(width) + "x" + std::to_string(height) +
                  ") differs from POINTS " + std::to_string(points));
  }
  std::uint64_t point_bytes = 0;
  for (std::size_t i = 0; i < sizes.size(); ++i) point_bytes += sizes[i] * counts[i];
  const std::uint64_t header_end = static_cast<std::uint64_t>(in.tellg());
  if (data == "binary") {
    const std::uint64_t need = points * point_bytes;
    if (file_size < header_end + need) {
      throw IoError(path + ": truncated PCD: " + std::to_string(points) + " points need " + std::to_string(need) +
                    " bytes of data, the file has " + std::to_string(file_size - header_end));
    }
  } else if (data == "binary_compressed") {
    std::uint32_t sz[2] = {0, 0};
    in.read(reinterpret_cast<char*>(sz), sizeof(sz));
    if (!in) throw IoError(path + ": truncated PCD: binary_compressed data has no size words");
    if (sz[1] != points * point_bytes) {
      throw IoError(path + ": corrupt PCD: uncompressed size " + std::to_string(sz[1]) + " differs from the " +
                    std::to_string(points * point_bytes) + " bytes the header declares");
    }
    if (file_size < header_end + 8 + sz[0]) {
      throw IoError(path + ": truncated PCD: compressed data is " + std::to_string(sz[0]) + " bytes, the file has " +
                    std::to_string(file_size - header_end - 8));
    }
  } else if (data == "ascii") {
    std::uint64_t rows = 0;
    while (std::getline(in, line)) {
      if (!splitFields(line).empty()) ++rows;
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

// Validates a PLY header and that the vertex data fits in the file.
void checkPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::uint64_t file_size = fs::file_size(path);
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) throw IoError(path + ": not a PLY file (no 'ply' magic)");
  std::string format, element;
  std::uint64_t vertices = 0, vertex_bytes = 0;
  bool vertex_first = false, seen_element = false, vertex_has_list = false, ended = false;
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no);
    const auto f = splitFields(line);
    if (f.empty()) continue;
    if (f[0] == "end_header") { ended = true; break; }
    if (f[0] == "format" && f.size() >= 2) format = f[1];
    else if (f[0] == "element" && f.size() == 3) {
      element = f[1];
      if (element == "vertex") { vertices = toCount(f[2], where); vertex_first = !seen_element; }
      seen_element = true;
    } else if (f[0] == "property" && element == "vertex") {
      if (f.size() >= 2 && f[1] == "list") vertex_has_list = true;
      else if (f.size() == 3) {
        const std::uint64_t s = plyTypeSize(f[1]);
        if (s == 0) throw IoError(where + ": unknown PLY property type '" + f[1] + "'");
        vertex_bytes += s;
      }
    }
  }
  if (!ended) throw IoError(path + ": PLY header is truncated (no end_header)");
  if (format.empty()) throw IoError(path + ": PLY header has no format line");
  const std::uint64_t header_end = static_cast<std::uint64_t>(in.tellg());
  if (!vertex_first || vertex_has_list) return;  // unusual layouts: leave the checks to PCL
  if (format == "ascii") {
    std::uint64_t rows = 0;
    while (rows < vertices && std::getline(in, line)) {
      if (!splitFields(line).empty()) ++rows;
    }
    if (rows < vertices) {
      throw IoError(path + ": truncated PLY: " + std::to_string(vertices) + " vertices declared, " +
                    std::to_string(rows) + " present");
    }
  } else if (file_size < header_end + vertices * vertex_bytes) {
    throw IoError(path + ": truncated PLY: " + std::to_string(vertices) + " vertices need " +
                  std::to_string(vertices * vertex_bytes) + " bytes, the file has " +
                  std::to_string(file_size - header_end));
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
  for (const char* f : {"x", "y", "z"}) {
    if (pcl::getFieldIndex(blob, f) < 0) throw IoError(path + ": the cloud has no '" + f + "' field");
  }
  auto cloud = pcl::make_shared<pcl::PointCloud<PointT>>();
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
  if (rc < 0) throw IoError(path + ": cannot write point cloud");
}

template pcl::PointCloud<pcl::PointXYZ>::Ptr loadCloud<pcl::PointXYZ>(const std::string&);
template pcl::PointCloud<pcl::PointXYZRGB>::Ptr loadCloud<pcl::PointXYZRGB>(const std::string&);
template void saveCloud<pcl::PointXYZ>(const std::string&, const pcl::PointCloud<pcl::PointXYZ>&);
template void saveCloud<pcl::PointXYZRGB>(const std::string&, const pcl::PointCloud<pcl::PointXYZRGB>&);

}  // namespace demoseg::io
