#pragma once
// A one-line progress bar for long runs, drawn only when stdout is a terminal (quiet in pipes, logs and CI).
#include <unistd.h>

#include <cstdio>
#include <string>

namespace demoseg::tool {

class ProgressBar {
 public:
  ProgressBar(std::string label, std::size_t total)
      : label_(std::move(label)), total_(total), enabled_(isatty(fileno(stdout)) != 0) {}
  ~ProgressBar() { done(); }
  void update(std::size_t done, const std::string& note = {}) {
    if (!enabled_ || total_ == 0) return;
    const int width = 30;
    const int filled = static_cast<int>(width * done / total_);
    std::printf("\r%s [%s%s] %zu/%zu %s\033[K", label_.c_str(), std::string(filled, '#').c_str(),
                std::string(width - filled, '.').c_str(), done, total_, note.c_str());
    std::fflush(stdout);
    drawn_ = true;
  }
  void done() {
    if (enabled_ && drawn_) std::printf("\r\033[K");
    std::fflush(stdout);
    drawn_ = false;
  }

 private:
  std::string label_;
  std::size_t total_;
  bool enabled_;
  bool drawn_ = false;
};

}  // namespace demoseg::tool
