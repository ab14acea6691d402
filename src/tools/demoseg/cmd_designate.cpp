// `demoseg designate DATASET --json FILE`: laser designation over a recorded sequence (issue 8, items 2-5, 7;
// paper Sect. 5; docs/hri.md). Per frame: the laser spot (pixel and camera-frame point, or null), and the
// way-points and primitives formed so far; sequences that ended without a primitive are listed with their
// status. Frame times are the dataset's timestamps.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/hri/designation_json.hpp"
#include "demoseg/hri/designator.hpp"
#include "demoseg/hri/tone.hpp"
#include "demoseg/io/dataset.hpp"

namespace demoseg::tool {
namespace {

struct Options {
  std::string dataset, json, ack_wav;
  double dwell_time_s = 2.5, dwell_radius_m = 0.015, tube_radius_m = 0.015, tube_depth_m = 0.02, gap_s = 1.5;
  bool play = false, quiet = false;
};

nlohmann::json vec(const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

nlohmann::json waypointJson(const hri::Waypoint& w) { return nlohmann::json::parse(hri::waypointToJson(w)); }

nlohmann::json primitiveJson(const hri::DesignatedPrimitive& p) {
  return nlohmann::json::parse(hri::primitiveToJson(p));
}

int runDesignate(const Options& o) {
  hri::DesignatorParams params;
  params.dwell.time_s = o.dwell_time_s;
  params.dwell.radius_m = o.dwell_radius_m;
  params.gesture.tube_radius_m = o.tube_radius_m;
  params.gesture.tube_depth_m = o.tube_depth_m;
  params.gesture.sequence_gap_s = o.gap_s;
  params.validate();  // bad options fail before any file is read
  const auto ds = io::Dataset::open(o.dataset);
  if (!ds.hasRgb())
    throw DataError(o.dataset + ": has no rgb/ images; designation tracks the laser spot in the registered RGB image");
  if (ds.size() == 0) throw DataError(o.dataset + ": has no frames");

  std::string wav = o.ack_wav;
  if (o.play && wav.empty()) wav = (std::filesystem::temp_directory_path() / "demoseg-ack.wav").string();
  if (!wav.empty()) hri::writeToneWav(wav, hri::ToneParams{});
  int played = 0;
  const bool can_play = o.play && hri::audioOutputAvailable();
  hri::Designator designator(ds.camera(), params, [&](const hri::Waypoint& w) {
    if (can_play && hri::playWavAsync(wav)) ++played;
    if (!o.quiet)
      std::cerr << "designate: way-point " << w.index << " at t = " << w.time_s << " s (frame " << w.frame << ")\n";
  });

  nlohmann::json frames = nlohmann::json::array();
  nlohmann::json waypoints = nlohmann::json::array(), primitives = nlohmann::json::array(),
                 rejected = nlohmann::json::array();
  auto addSequences = [&](const std::vector<hri::SequenceResult>& seqs) {
    for (const auto& s : seqs) {
      nlohmann::json ids = nlohmann::json::array();
      for (const auto& w : s.waypoints) ids.push_back(w.index);
      if (s.primitive) {
        nlohmann::json p = primitiveJson(*s.primitive);
        p["status"] = hri::toString(s.status);
        p["time"] = s.time_s;
        primitives.push_back(p);
      } else {
        rejected.push_back({{"status", hri::toString(s.status)}, {"message", s.message}, {"waypoints", ids},
                            {"time", s.time_s}});
      }
      if (!o.quiet) std::cerr << "designate: sequence ended: " << hri::toString(s.status) << ": " << s.message << "\n";
    }
  };
  int spot_frames = 0;
  for (std::size_t k = 0; k < ds.size(); ++k) {
    const auto rgb = ds.rgb(k);
    if (!rgb) throw DataError(o.dataset + ": frame " + std::to_string(k) + " has no RGB image");
    const auto depth = ds.depth(k);
    const double t = ds.timestamp(k);
    const auto f = designator.process(static_cast<int>(k), t, *rgb, depth);
    if (f.waypoint) waypoints.push_back(waypointJson(*f.waypoint));
    addSequences(f.sequences);
    if (k + 1 == ds.size()) addSequences(designator.finish());
    nlohmann::json e = {{"index", k}, {"time", t}, {"status", hri::toString(f.spot.status)}};
    if (f.spot.ok()) {
      ++spot_frames;
      e["spot"] = {{"pixel", {f.spot.pixel.x(), f.spot.pixel.y()}}, {"point", vec(f.spot.point)},
                   {"colour", hri::toString(f.spot.colour)}, {"track", f.spot.track}};
    } else {
      e["spot"] = nullptr;
      if (f.spot.status == hri::SpotStatus::NoDepth || f.spot.status == hri::SpotStatus::OutOfRange)
        e["spot_pixel_without_point"] = {f.spot.pixel.x(), f.spot.pixel.y()};
    }
    e["waypoints"] = waypoints;
    e["primitives"] = primitives;
    e["rejected"] = rejected;
    frames.push_back(std::move(e));
  }
  nlohmann::json out = {{"dataset", o.dataset},
                        {"frames", frames},
                        {"params",
                         {{"dwell_time_s", params.dwell.time_s},
                          {"dwell_radius_m", params.dwell.radius_m},
                          {"max_dropout_s", params.dwell.max_dropout_s},
                          {"sequence_gap_s", params.gesture.sequence_gap_s},
                          {"close_radius_m", params.gesture.close_radius_m},
                          {"tube_radius_m", params.gesture.tube_radius_m},
                          {"tube_depth_m", params.gesture.tube_depth_m}}},
                        {"summary",
                         {{"frames", ds.size()},
                          {"spot_frames", spot_frames},
                          {"waypoints", waypoints.size()},
                          {"primitives", primitives.size()},
                          {"rejected", rejected.size()},
                          {"acknowledgement_wav", wav.empty() ? nlohmann::json(nullptr) : nlohmann::json(wav)},
                          {"acknowledgements_played", played}}}};
  std::ofstream f(o.json, std::ios::binary | std::ios::trunc);
  if (!f) throw IoError(o.json + ": cannot write the JSON output");
  f << out.dump(1) << "\n";
  if (!f) throw IoError(o.json + ": write failed");
  std::cout << "designate: " << ds.size() << " frames, spot in " << spot_frames << ", " << waypoints.size()
            << " way-point(s), " << primitives.size() << " primitive(s), " << rejected.size()
            << " sequence(s) without a primitive; played " << played << " acknowledgement(s)"
            << (o.play && !can_play ? " (no audio device)" : "") << "\n";
  std::cout << "designate: ok\n";
  return 0;
}

}  // namespace

void addDesignate(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("designate", "Laser designation: track the supervisor's laser spot, form dwell "
                                              "way-points and turn them into walled-in tubes and no-go regions (JSON)");
  auto o = std::make_shared<Options>();
  cmd->add_option("dataset", o->dataset, "dataset folder with registered rgb/ and depth/")->required();
  cmd->add_option("--json", o->json, "write the per-frame result as JSON to FILE")->required();
  cmd->add_option("--dwell-time", o->dwell_time_s, "dwell time T in seconds, 2..3 (default 2.5)");
  cmd->add_option("--dwell-radius", o->dwell_radius_m, "dwell radius R in metres (default 0.015)");
  cmd->add_option("--tube-radius", o->tube_radius_m, "radius of designated tubes in metres (default 0.015)");
  cmd->add_option("--tube-depth", o->tube_depth_m, "their axis behind the wall's surface in metres (default 0.02)");
  cmd->add_option("--sequence-gap", o->gap_s, "pointer off this long ends a sequence, seconds (default 1.5)");
  cmd->add_option("--ack-wav", o->ack_wav, "write the acknowledgement tone to this WAV file");
  cmd->add_flag("--play", o->play, "play the tone at each way-point where an audio device exists");
  cmd->add_flag("--quiet", o->quiet, "print only the summary line");
  cmd->callback([&run, o] { run = [o] { return runDesignate(*o); }; });
}

}  // namespace demoseg::tool
