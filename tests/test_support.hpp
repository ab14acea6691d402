#pragma once
// Helpers shared by the tests: a scratch folder per test, and the path of ../shared/data.
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace demoseg::test {

/// A fresh, empty folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("demoseg-test-" + tag + "-" + std::to_string(rd()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string str() const { return path_.string(); }
  std::string operator/(const std::string& rel) const { return (path_ / rel).string(); }

 private:
  std::filesystem::path path_;
};

inline std::string sharedData(const std::string& rel) { return std::string(DEMOSEG_SHARED_DATA) + "/" + rel; }
inline bool haveSharedData(const std::string& rel) { return std::filesystem::exists(sharedData(rel)); }

inline void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

}  // namespace demoseg::test

#define DEMOSEG_REQUIRE_SHARED(rel)                                                        \
  do {                                                                                     \
    if (!demoseg::test::haveSharedData(rel)) {                                             \
      WARN("SKIPPED: ../shared/data/" << rel << " is absent (real scans are not bundled)"); \
      return;                                                                              \
    }                                                                                      \
  } while (0)
