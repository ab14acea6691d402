#include "demoseg/autonomy/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "demoseg/core/error.hpp"
#include "demoseg/io/plot.hpp"
#include "demoseg/io/png.hpp"

namespace demoseg::autonomy {

namespace {
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const std::size_t i = std::size_t(std::floor(pos));
  const double f = pos - double(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

nlohmann::json pose2d(const Pose& T) {
  // x, z on the floor and the heading, as in sim::BasePose (world or model frame).
  const Eigen::Matrix3d R = T.linear();
  return {T.translation().x(), T.translation().z(), std::atan2(R(0, 2), R(2, 2))};
}

nlohmann::json vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// The supervisor's designations as log.json and the step scenes both give them.
nlohmann::json designatedJson(const Designated& d) {
  nlohmann::json tubes = nlohmann::json::array(), regions = nlohmann::json::array(), wps = nlohmann::json::array();
  for (const auto& c : d.tubes) tubes.push_back({{"a", vec3(c.a)}, {"b", vec3(c.b)}, {"radius", c.radius}});
  for (const auto& poly : d.no_go) {
    nlohmann::json v = nlohmann::json::array();
    for (const auto& q : poly) v.push_back(vec3(q));
    regions.push_back(v);
  }
  for (const auto& w : d.waypoints) wps.push_back(vec3(w));
  return {{"tubes", tubes}, {"no_go", regions}, {"waypoints", wps}};
}

// Written next to its final name and renamed over it: a reader polling the folder (demoseg serve) sees the
// old file or the new one, never a part.
void writeAtomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    if (!out) throw OutputError(tmp + ": cannot write");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw OutputError(path + ": cannot rename " + tmp + " to it: " + ec.message());
}

std::string fmt(double v, int prec = 2) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}
}  // namespace

void writeScene(const std::string& dir, const std::string& stem, const SceneSnapshot& sc, const StepLog* step,
                double progress, std::optional<double> true_progress) {
  if (sc.points.size() != sc.labels.size()) {
    throw OutputError(dir + "/" + stem + ".pcd: " + std::to_string(sc.points.size()) + " points but " +
                      std::to_string(sc.labels.size()) + " labels");
  }
  // Binary PCD 0.7 (PCL's and three.js's PCDLoader's format): 13 bytes a point.
  const std::size_t n = sc.points.size();
  std::string pcd = "# .PCD v0.7 - demoseg scene (model frame; label: 1 wall, 2 obstacle, 3 other, 4 demolished)\n"
                    "VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 1\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH " +
                    std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) +
                    "\nDATA binary\n";
  const std::size_t head = pcd.size();
  pcd.resize(head + 13 * n);
  for (std::size_t i = 0; i < n; ++i) {
    std::memcpy(&pcd[head + 13 * i], sc.points[i].data(), 12);
    pcd[head + 13 * i + 12] = char(sc.labels[i]);
  }
  writeAtomically(dir + "/" + stem + ".pcd", pcd);

  nlohmann::json j;
  j["cloud"] = stem + ".pcd";
  j["points"] = n;
  j["labelled"] = sc.labelled;
  j["labels_from_plane"] = sc.labels_from_plane;
  j["labels"] = {{"1", "wall"}, {"2", "obstacle"}, {"3", "other"}, {"4", "demolished"}};
  j["frame"] = "model (the survey's camera: x right, y down, z forward), metres";
  j["progress"] = progress;
  j["true_progress"] = true_progress ? nlohmann::json(*true_progress) : nlohmann::json();
  if (step) {
    j["step"] = step->step;
    j["subtask"] = step->subtask;
    j["plan_status"] = step->plan_status;
    j["frame_status"] = step->frame_status;
    j["frame_message"] = step->frame_message;
    j["dead_reckoned"] = step->dead_reckoned;
    j["collision"] = step->collision;
    j["measured_area_m2"] = step->measured_area_m2;
    j["contact"] = {{"point", vec3(step->contact.point)}, {"along_m", step->contact.along_m},
                    {"height_m", step->contact.height_m}, {"tilt_deg", step->contact.tilt_deg}, {"roll_deg", step->contact.roll_deg}};
  }
  nlohmann::json wall = nlohmann::json::array();
  for (const auto& c : sc.wall) wall.push_back(vec3(c));
  j["wall"] = {{"corners", wall}, {"normal", vec3(sc.wall_normal)}};
  nlohmann::json tubes = nlohmann::json::array();
  for (const Cylinder& t : sc.tubes) {
    tubes.push_back({{"point", vec3(t.point)}, {"direction", vec3(t.direction.normalized())}, {"radius", t.radius},
                     {"length", t.length}});
  }
  j["tubes"] = tubes;
  j["designated"] = designatedJson(sc.designated);
  nlohmann::json ux = nlohmann::json::array();
  for (const auto& c : sc.unexplained) ux.push_back({{"centre", vec3(c.a)}, {"radius", c.radius}});
  j["unexplained"] = ux;
  const auto tum = poseToTum(sc.camera);
  j["camera_tum"] = tum;
  j["pushed"] = sc.pushed ? vec3(*sc.pushed) : nlohmann::json();
  writeAtomically(dir + "/" + stem + ".json", j.dump(1) + "\n");
}

DemolitionSummary summarize(const DemolitionReport& r, const GroundTruth* truth) {
  DemolitionSummary s;
  s.status = r.status;
  s.message = r.message;
  s.collisions = r.collisions;
  s.progress = r.progress;
  s.steps = 0;
  std::vector<double> times, area_err;
  double prog_err = -1;
  for (const StepLog& st : r.steps) {
    times.push_back(st.plan_ms + st.perception_ms);
    if (st.plan_status != "ok") {
      ++s.failed_plans;
      continue;
    }
    ++s.steps;
    if (st.true_progress) prog_err = std::max(prog_err, 100.0 * std::abs(st.progress - *st.true_progress));
    if (st.truth) {
      if (st.truth->removed_area_m2 > 0) {
        area_err.push_back(100.0 * std::abs(st.measured_area_m2 - st.truth->removed_area_m2) / st.truth->removed_area_m2);
      } else {
        s.empty_push_area_max_m2 = std::max(s.empty_push_area_max_m2, st.measured_area_m2);
      }
    }
  }
  s.step_time_median_ms = quantile(times, 0.5);
  s.step_time_p95_ms = quantile(times, 0.95);
  s.progress_error_max_pp = prog_err;
  if (!area_err.empty()) {
    s.push_area_error_max_pct = *std::max_element(area_err.begin(), area_err.end());
    s.push_area_error_median_pct = quantile(area_err, 0.5);
  }
  if (truth) {
    s.removable_bricks = truth->removableBricks();
    s.demolished_bricks = truth->demolishedBricks();
    s.standing_removable = truth->standingRemovable();
    s.demolished_fraction = s.removable_bricks > 0 ? double(s.demolished_bricks) / s.removable_bricks : 0.0;
    s.true_progress = truth->trueProgress();
    s.collisions = truth->collisions();
    s.walled_in_pushes = truth->walledInPushes();
  }
  if (r.approach.true_error_m) s.approach_true_error_m = *r.approach.true_error_m;
  if (r.approach.true_error_deg) s.approach_true_error_deg = *r.approach.true_error_deg;
  for (const SubtaskLog& t : r.subtasks) {
    if (t.true_error_m) s.relocate_true_error_max_m = std::max(s.relocate_true_error_max_m, *t.true_error_m);
    if (t.true_error_deg) s.relocate_true_error_max_deg = std::max(s.relocate_true_error_max_deg, *t.true_error_deg);
    if (t.true_along_error_m)
      s.relocate_true_along_error_max_m = std::max(s.relocate_true_along_error_max_m, *t.true_along_error_m);
  }
  s.tube_relocalised = r.tube_relocalised;
  s.tube_rejected = r.tube_rejected;
  s.tube_refined = r.tube_refined;
  return s;
}

void writeRunFolder(const std::string& dir, const DemolitionReport& r, const DemolitionSummary& s,
                    const std::string& title) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw OutputError(dir + ": cannot create the run folder: " + ec.message());
  const auto writeText = [&](const std::string& name, const std::string& text) {
    const std::string path = dir + "/" + name;
    std::ofstream out(path);
    out << text;
    if (!out) throw OutputError(path + ": cannot write");
  };
  // log.json: every step.
  nlohmann::json log;
  log["status"] = r.status;
  log["message"] = r.message;
  log["last_pass_rejections"] = r.last_pass_rejections;  // {} unless status "done"
  log["wall_area_m2"] = r.wall_area_m2;
  log["approach"] = {{"search_turns", r.approach.search_turns},
                     {"iterations", r.approach.iterations},
                     {"standoff_m", r.approach.standoff_m},
                     {"measured_error_m", r.approach.measured_error_m},
                     {"measured_error_deg", r.approach.measured_error_deg},
                     {"true_error_m", r.approach.true_error_m ? nlohmann::json(*r.approach.true_error_m) : nlohmann::json()},
                     {"true_error_deg", r.approach.true_error_deg ? nlohmann::json(*r.approach.true_error_deg) : nlohmann::json()}};
  nlohmann::json subtasks = nlohmann::json::array();
  for (const SubtaskLog& t : r.subtasks) {
    subtasks.push_back({{"index", t.index},
                        {"along_m", {t.along_min_m, t.along_max_m}},
                        {"standoff_m", t.standoff_m},
                        {"contacts", t.contacts},
                        {"reached_error_m", t.reached_error_m},
                        {"reached_error_deg", t.reached_error_deg},
                        {"dead_reckoned", t.dead_reckoned},
                        {"retakes", t.retakes},
                        {"odometry_faults", t.odometry_faults},
                        {"off_floor_m", t.off_floor_m},
                        {"off_floor_deg", t.off_floor_deg},
                        {"resurvey_chained", t.resurvey_chained},
                        {"true_error_m", t.true_error_m ? nlohmann::json(*t.true_error_m) : nlohmann::json()},
                        {"true_error_deg", t.true_error_deg ? nlohmann::json(*t.true_error_deg) : nlohmann::json()},
                        {"true_along_error_m", t.true_along_error_m ? nlohmann::json(*t.true_along_error_m) : nlohmann::json()}});
  }
  log["subtasks"] = subtasks;
  log["tube_check"] = {{"relocalised", r.tube_relocalised},
                       {"rejected", r.tube_rejected},
                       {"events", r.tube_events},
                       {"refined", r.tube_refined},
                       {"refine_abs_m", r.tube_refine_abs_m}};
  nlohmann::json steps = nlohmann::json::array();
  for (const StepLog& st : r.steps) {
    nlohmann::json j = {{"step", st.step},
                        {"subtask", st.subtask},
                        {"base_estimate", pose2d(st.base_estimate)},
                        {"contact", {{"point", {st.contact.point.x(), st.contact.point.y(), st.contact.point.z()}},
                                     {"along_m", st.contact.along_m},
                                     {"height_m", st.contact.height_m},
                                     {"tilt_deg", st.contact.tilt_deg}, {"roll_deg", st.contact.roll_deg}}},
                        {"contacts_checked", st.contacts_checked},
                        {"contacts_rejected", st.contacts_rejected},
                        {"plan_status", st.plan_status},
                        {"plan_ms", st.plan_ms},
                        {"perception_ms", st.perception_ms},
                        {"frame_status", st.frame_status},
                        {"frame_message", st.frame_message},
                        {"dead_reckoned", st.dead_reckoned},
                        {"retakes", st.retakes},
                        {"collision", st.collision},
                        {"measured_area_m2", st.measured_area_m2},
                        {"occlusion_fill_m2", st.occlusion_fill_m2},
                        {"progress", st.progress}};
    if (st.base_true) j["base_true"] = pose2d(*st.base_true);
    if (st.collision) j["collision_what"] = st.collision_what;
    if (st.measured_standoff_m > 0) j["measured_standoff_m"] = st.measured_standoff_m;
    if (st.camera_tilt_deg != 0) j["camera_tilt_deg"] = st.camera_tilt_deg;
    if (st.pair_registered) j["pair_registered"] = true;
    if (st.plane_refit) j["plane_refit"] = {{"offset_mm", st.plane_refit_offset_mm}, {"angle_deg", st.plane_refit_angle_deg}};
    if (st.truth) {
      j["true"] = {{"pushed", st.truth->pushed},
                   {"fallen", st.truth->fallen},
                   {"blocked", st.truth->blocked},
                   {"walled_in", st.truth->walled_in},
                   {"course_hit", st.truth->course_hit},
                   {"area_m2", st.truth->removed_area_m2}};
    }
    if (st.true_progress) j["true_progress"] = *st.true_progress;
    steps.push_back(j);
  }
  log["steps"] = steps;
  log["designated"] = designatedJson(r.designated);
  log["designated"]["rejected"] = r.designation_rejected;
  writeText("log.json", log.dump(1) + "\n");
  // summary.json: the figures of the issue.
  const auto opt = [](double v) { return v < 0 ? nlohmann::json() : nlohmann::json(v); };
  nlohmann::json standing = nlohmann::json::array();
  for (const auto& [course, along] : s.standing_removable) standing.push_back({{"course", course}, {"along_m", along}});
  nlohmann::json sum = {{"status", s.status},
                        {"message", s.message},
                        {"collisions", s.collisions},
                        {"walled_in_pushes", s.walled_in_pushes < 0 ? nlohmann::json() : nlohmann::json(s.walled_in_pushes)},
                        {"removable_bricks", s.removable_bricks < 0 ? nlohmann::json() : nlohmann::json(s.removable_bricks)},
                        {"demolished_bricks", s.demolished_bricks < 0 ? nlohmann::json() : nlohmann::json(s.demolished_bricks)},
                        {"demolished_fraction", s.demolished_fraction},
                        {"standing_removable", standing},
                        {"progress", s.progress},
                        {"true_progress", opt(s.true_progress)},
                        {"progress_error_max_pp", opt(s.progress_error_max_pp)},
                        {"push_area_error_max_pct", opt(s.push_area_error_max_pct)},
                        {"push_area_error_median_pct", opt(s.push_area_error_median_pct)},
                        {"empty_push_area_max_m2", s.empty_push_area_max_m2},
                        {"steps", s.steps},
                        {"failed_plans", s.failed_plans},
                        {"step_time_ms", {{"median", s.step_time_median_ms}, {"p95", s.step_time_p95_ms}}},
                        {"approach_true_error_m", opt(s.approach_true_error_m)},
                        {"approach_true_error_deg", opt(s.approach_true_error_deg)},
                        {"relocate_true_error_max_m", opt(s.relocate_true_error_max_m)},
                        {"relocate_true_error_max_deg", opt(s.relocate_true_error_max_deg)},
                        {"relocate_true_along_error_max_m", opt(s.relocate_true_along_error_max_m)},
                        {"tube_relocalised", s.tube_relocalised},
                        {"tube_refined", s.tube_refined},
                        {"tube_rejected", s.tube_rejected}};
  // The end's 3D scene before summary.json: a page polling the folder takes summary.json for "finished".
  if (!r.final_scene.points.empty()) writeScene(dir, "final", r.final_scene, nullptr, r.progress, r.true_progress);
  writeAtomically(dir + "/summary.json", sum.dump(1) + "\n");
  // progress.png: estimated against true progress per step.
  io::Series est{"estimated", {}, {}, io::seriesColour(0)}, tru{"true", {}, {}, io::seriesColour(1), true};
  for (const StepLog& st : r.steps) {
    est.x.push_back(st.step + 1);
    est.y.push_back(100 * st.progress);
    if (st.true_progress) {
      tru.x.push_back(st.step + 1);
      tru.y.push_back(100 * *st.true_progress);
    }
  }
  io::PlotSpec spec;
  spec.title = "Task progress: " + title;
  spec.xlabel = "push";
  spec.ylabel = "wall area demolished (%)";
  spec.ymin = 0;
  std::vector<io::Series> series{est};
  if (!tru.x.empty()) series.push_back(tru);
  if (!est.x.empty()) io::writeLinePlot(dir + "/progress.png", spec, series);
  if (!r.final_view.empty()) io::writePngRgb(dir + "/final.png", r.final_view);
  // report.md
  std::string md = "# Closed-loop demolition: " + title + "\n\n";
  md += "Status: **" + s.status + "** (" + s.message + ")\n\n";
  md += "| figure | value | target |\n|---|---|---|\n";
  md += "| collisions | " + std::to_string(s.collisions) + " | 0 |\n";
  if (s.walled_in_pushes > 0 || !r.designated.tubes.empty()) {
    md += "| of which pushes in front of a walled-in tube | " + std::to_string(s.walled_in_pushes) + " | 0 |\n";
  }
  if (!r.designated.tubes.empty() || !r.designated.no_go.empty()) {
    md += "| designated: tube segments / no-go regions / way-points | " + std::to_string(r.designated.tubes.size()) +
          " / " + std::to_string(r.designated.no_go.size()) + " / " + std::to_string(r.designated.waypoints.size()) +
          " |  |\n";
  }
  for (const auto& m : r.designation_rejected) md += "| designation refused | " + m + " |  |\n";
  if (s.removable_bricks >= 0) {
    md += "| bricks demolished / removable | " + std::to_string(s.demolished_bricks) + " / " +
          std::to_string(s.removable_bricks) + " (" + fmt(100 * s.demolished_fraction, 1) + " %) | >= 95 % |\n";
    if (!s.standing_removable.empty()) {
      std::string left;
      for (const auto& [course, along] : s.standing_removable) {
        left += (left.empty() ? "" : ", ") + std::string("course ") + std::to_string(course) + " at " + fmt(along, 2) + " m";
      }
      md += "| removable bricks left (ground truth) | " + left + " |  |\n";
    }
  }
  if (s.progress_error_max_pp >= 0) md += "| progress error, max | " + fmt(s.progress_error_max_pp) + " pp | <= 3 pp |\n";
  if (s.push_area_error_max_pct >= 0) {
    md += "| push area error, median / max | " + fmt(s.push_area_error_median_pct) + " / " +
          fmt(s.push_area_error_max_pct) + " % | <= 10 % |\n";
  }
  md += "| pushes | " + std::to_string(s.steps) + " |  |\n";
  md += "| step time (perception + planning CPU), median / p95 | " + fmt(s.step_time_median_ms, 1) + " / " +
        fmt(s.step_time_p95_ms, 1) + " ms |  |\n";
  if (s.approach_true_error_m >= 0) {
    md += "| approach: standoff / heading error (true) | " + fmt(1000 * s.approach_true_error_m, 1) + " mm / " +
          fmt(s.approach_true_error_deg) + " deg | <= 10 mm / 1 deg |\n";
  }
  if (s.relocate_true_error_max_m >= 0) {
    md += "| relocations: max standoff / heading error (true) | " + fmt(1000 * s.relocate_true_error_max_m, 1) +
          " mm / " + fmt(s.relocate_true_error_max_deg) + " deg |  |\n";
  }
  if (s.relocate_true_along_error_max_m >= 0) {
    md += "| relocations: max error along the wall (true) | " + fmt(1000 * s.relocate_true_along_error_max_m, 1) +
          " mm |  |\n";
  }
  md += "| poses the tube check re-localised / refused | " + std::to_string(s.tube_relocalised) + " / " +
        std::to_string(s.tube_rejected) + " |  |\n";
  md += "\n![final front view](final.png)\n\n![progress](progress.png)\n";
  writeText("report.md", md);
}

}  // namespace demoseg::autonomy
