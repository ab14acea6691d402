#pragma once
// Shared by the fuzz targets: the readers take paths, so each input is written to a file in a private
// scratch folder (on /dev/shm when there is one) and read back from there.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace demoseg::fuzz {

/// A scratch folder of this process, removed at exit.
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const char* base = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
    std::string tmpl = std::string(base) + "/demoseg-fuzz-XXXXXX";
    if (!::mkdtemp(tmpl.data())) std::abort();
    static const std::string keep = tmpl;
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(keep, ec);
    });
    return std::filesystem::path(tmpl);
  }();
  return dir;
}

inline void writeBytes(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) std::abort();
}

/// Writes the input to scratch()/name and returns its path.
inline std::string inputFile(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const auto p = scratch() / name;
  writeBytes(p, data, size);
  return p.string();
}

}  // namespace demoseg::fuzz
