// The acoustic acknowledgement (issue 8, item 3): the WAV's rate, length and tone frequency, measured from
// the samples read back through libsndfile; playing never fails without an audio device.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

#include "demoseg/core/error.hpp"
#include "demoseg/hri/tone.hpp"

using namespace demoseg;

namespace {
// Frequency from the samples: the power peak of a DFT scanned in 1 Hz steps (Goertzel), refined parabolically.
double peakFrequency(const std::vector<float>& x, int rate) {
  auto power = [&](double f) {
    const double w = 2 * 3.14159265358979323846 * f / rate;
    double re = 0, im = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      re += x[i] * std::cos(w * i);
      im -= x[i] * std::sin(w * i);
    }
    return re * re + im * im;
  };
  double best_f = 0, best_p = -1;
  for (double f = 100; f <= 5000; f += 10) {
    const double p = power(f);
    if (p > best_p) best_p = p, best_f = f;
  }
  for (double f = best_f - 10; f <= best_f + 10; f += 0.5) {
    const double p = power(f);
    if (p > best_p) best_p = p, best_f = f;
  }
  return best_f;
}
}  // namespace

TEST_CASE("the acknowledgement WAV has the rate, length and tone frequency asked for", "[hri][tone]") {
  const auto path = (std::filesystem::temp_directory_path() / "demoseg_test_ack.wav").string();
  for (const auto& [rate, freq, dur] : {std::tuple{44100, 1000.0, 0.15}, std::tuple{16000, 660.0, 0.3}}) {
    hri::ToneParams p;
    p.sample_rate_hz = rate;
    p.frequency_hz = freq;
    p.duration_s = dur;
    hri::writeToneWav(path, p);
    const hri::WavData w = hri::readWav(path);
    CHECK(w.sample_rate_hz == rate);
    CHECK(w.channels == 1);
    CHECK(w.samples.size() == static_cast<std::size_t>(std::lround(dur * rate)));
    CHECK(peakFrequency(w.samples, rate) == Approx(freq).margin(2.0));
    // Zero crossings agree: two per period.
    int crossings = 0;
    for (std::size_t i = 1; i < w.samples.size(); ++i) crossings += (w.samples[i - 1] < 0) != (w.samples[i] < 0);
    CHECK(crossings / (2.0 * dur) == Approx(freq).epsilon(0.02));
    // Faded in and out (no click), amplitude as asked.
    CHECK(std::abs(w.samples.front()) < 0.01);
    CHECK(std::abs(w.samples.back()) < 0.05);
    float peak = 0;
    for (float s : w.samples) peak = std::max(peak, std::abs(s));
    CHECK(peak == Approx(0.5).margin(0.01));
  }
  std::filesystem::remove(path);
}

TEST_CASE("playing the tone never fails, with or without an audio device", "[hri][tone]") {
  const auto path = (std::filesystem::temp_directory_path() / "demoseg_test_ack_play.wav").string();
  hri::writeToneWav(path);
  const bool device = hri::audioOutputAvailable();
  bool played = false;
  CHECK_NOTHROW(played = hri::playWavAsync(path));
  if (!device) CHECK_FALSE(played);
  CHECK_NOTHROW(hri::playWavAsync("/nonexistent/ack.wav"));
}

TEST_CASE("writing the WAV where it cannot be written names the file", "[hri][tone][bad-input]") {
  CHECK_THROWS_WITH(hri::writeToneWav("/nonexistent/dir/ack.wav"), Catch::Contains("/nonexistent/dir/ack.wav"));
  CHECK_THROWS_AS(hri::readWav("/nonexistent/ack.wav"), IoError);
  hri::ToneParams bad;
  bad.frequency_hz = 30000;
  CHECK_THROWS_AS(hri::toneSamples(bad), ParameterError);
}
