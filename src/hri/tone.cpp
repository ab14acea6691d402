#include "demoseg/hri/tone.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <sndfile.h>

#include "demoseg/core/error.hpp"

extern char** environ;

namespace demoseg::hri {
namespace {
constexpr double kPi = 3.14159265358979323846;

std::string findPlayer() {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  for (const char* name : {"aplay", "paplay"}) {
    std::size_t start = 0;
    while (start <= dirs.size()) {
      const std::size_t end = dirs.find(':', start);
      const std::string dir = dirs.substr(start, end == std::string::npos ? std::string::npos : end - start);
      const std::string cand = (dir.empty() ? "." : dir) + "/" + name;
      if (::access(cand.c_str(), X_OK) == 0) return cand;
      if (end == std::string::npos) break;
      start = end + 1;
    }
  }
  return {};
}
}  // namespace

void ToneParams::validate() const {
  auto bad = [](const std::string& what) { throw ParameterError("hri::ToneParams: " + what); };
  if (sample_rate_hz < 8000 || sample_rate_hz > 192000) bad("sample_rate_hz must be in 8000..192000");
  if (!(frequency_hz > 0 && frequency_hz < 0.5 * sample_rate_hz)) bad("frequency_hz must be in (0, Nyquist)");
  if (!(duration_s > 0 && duration_s <= 5)) bad("duration_s must be in (0, 5] s");
  if (!(amplitude > 0 && amplitude <= 1)) bad("amplitude must be in (0, 1]");
  if (!(fade_s >= 0 && 2 * fade_s <= duration_s)) bad("fade_s must be in 0..duration_s/2");
}

std::vector<float> toneSamples(const ToneParams& p) {
  p.validate();
  const int n = static_cast<int>(std::lround(p.duration_s * p.sample_rate_hz));
  const int fade = static_cast<int>(std::lround(p.fade_s * p.sample_rate_hz));
  std::vector<float> s(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    double env = 1.0;
    const int edge = std::min(i, n - 1 - i);
    if (edge < fade) env = 0.5 - 0.5 * std::cos(kPi * edge / fade);
    s[i] = static_cast<float>(p.amplitude * env * std::sin(2.0 * kPi * p.frequency_hz * i / p.sample_rate_hz));
  }
  return s;
}

void writeToneWav(const std::string& path, const ToneParams& p) {
  const auto samples = toneSamples(p);
  SF_INFO info{};
  info.samplerate = p.sample_rate_hz;
  info.channels = 1;
  info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
  SNDFILE* f = sf_open(path.c_str(), SFM_WRITE, &info);
  if (!f) throw IoError(path + ": cannot write the acknowledgement WAV (" + sf_strerror(nullptr) + ")");
  const sf_count_t n = sf_write_float(f, samples.data(), static_cast<sf_count_t>(samples.size()));
  const int rc = sf_close(f);
  if (n != static_cast<sf_count_t>(samples.size()) || rc != 0)
    throw IoError(path + ": short write of the acknowledgement WAV");
}

WavData readWav(const std::string& path) {
  SF_INFO info{};
  SNDFILE* f = sf_open(path.c_str(), SFM_READ, &info);
  if (!f) throw IoError(path + ": cannot read as audio (" + sf_strerror(nullptr) + ")");
  WavData w;
  w.sample_rate_hz = info.samplerate;
  w.channels = info.channels;
  w.samples.resize(static_cast<std::size_t>(info.frames * info.channels));
  const sf_count_t got = sf_readf_float(f, w.samples.data(), info.frames);
  sf_close(f);
  if (got != info.frames) throw IoError(path + ": truncated audio file");
  return w;
}

bool audioOutputAvailable() {
  std::error_code ec;
  bool device = false;
  for (const auto& e : std::filesystem::directory_iterator("/dev/snd", ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("pcmC", 0) == 0 && !name.empty() && name.back() == 'p') device = true;
  }
  return device && !findPlayer().empty();
}

bool playWavAsync(const std::string& path) {
  try {
    if (!audioOutputAvailable()) return false;
    const std::string player = findPlayer();
    const bool is_aplay = player.size() >= 5 && player.compare(player.size() - 5, 5, "aplay") == 0 &&
                          player.find("paplay") == std::string::npos;
    std::vector<std::string> args{player};
    if (is_aplay) args.push_back("-q");
    args.push_back(path);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawn(&pid, player.c_str(), nullptr, nullptr, argv.data(), environ) != 0) return false;
    // Reap it without blocking the caller: a detached waiter thread would outlive nothing we own, so poll
    // once and leave zombies to the next call (at most one tone plays at a time in practice).
    static pid_t previous = 0;
    if (previous > 0) ::waitpid(previous, nullptr, WNOHANG);
    previous = pid;
    return true;
  } catch (...) {
    return false;
  }
}

}  // namespace demoseg::hri
