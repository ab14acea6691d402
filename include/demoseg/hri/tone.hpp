#pragma once
// The acoustic acknowledgement of a way-point (paper Sect. 5): a short tone, written as WAV with libsndfile
// and played where the machine has an audio output. Without one (a headless robot computer, a container)
// nothing is played and nothing fails: the way-point stands either way.
#include <string>
#include <vector>

namespace demoseg::hri {

struct ToneParams {
  int sample_rate_hz = 44100;
  double frequency_hz = 1000.0;  ///< 1 kHz: where hearing is most sensitive, above machine rumble
  double duration_s = 0.15;
  double amplitude = 0.5;        ///< of full scale
  double fade_s = 0.005;         ///< raised-cosine ramps at both ends (no clicks)
  void validate() const;
};

/// The tone as mono samples in [-1, 1].
std::vector<float> toneSamples(const ToneParams& params = {});
/// Writes the tone as a 16-bit PCM mono WAV; throws IoError naming the file.
void writeToneWav(const std::string& path, const ToneParams& params = {});

struct WavData {
  int sample_rate_hz = 0;
  int channels = 0;
  std::vector<float> samples;  ///< interleaved, [-1, 1]
};
/// Reads any file libsndfile reads; throws IoError naming the file.
WavData readWav(const std::string& path);

/// An ALSA playback device exists (/dev/snd/pcmC*D*p) and a player (aplay, paplay) is installed.
bool audioOutputAvailable();
/// Starts playing `path` in the background if audioOutputAvailable(); returns whether it started. Never
/// throws and never blocks on the playback.
bool playWavAsync(const std::string& path);

}  // namespace demoseg::hri
