#include "demoseg/eval/report.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "demoseg/core/error.hpp"

namespace fs = std::filesystem;

namespace demoseg::eval {

bool paperRow(const std::string& v, PaperRow& r) {
  // Table 1 of the paper (plane displacement as printed, segmentation index in %).
  if (v == "sac-ia") r = {2.66, 1.12, 0.87, 1.87, 4.72, 0};
  else if (v == "odom-naive") r = {1.27, 0.98, 0.73, 0.41, 0.97, 0};
  else if (v == "odom-naive-nofeedback") r = {1.32, 2.29, 1.09, 13.67, 14.36, 4};
  else if (v == "odom-refined") r = {1.51, 0.55, 0.25, 0.008, 0.13, 0};
  else return false;
  return true;
}

namespace {

std::string pm(const Stat& s, int prec) {
  char b[64];
  if (!std::isfinite(s.mean)) return "n/a";
  std::snprintf(b, sizeof b, "%.*f ± %.*f", prec, s.mean, prec, std::isfinite(s.std) ? s.std : 0.0);
  return b;
}
std::string num(double x, int prec) {
  char b[64];
  if (!std::isfinite(x)) return "n/a";
  std::snprintf(b, sizeof b, "%.*f", prec, x);
  return b;
}

struct Row {
  std::vector<std::string> cells;
};

std::vector<std::string> header() {
  return {"variant", "time ms (median)", "angle deg", "offset mm", "seg. index %", "errors", "lost",
          "pose err mm", "odom err mm", "RANSAC-GT angle deg", "RANSAC-GT seg. %", "paper: time s, P, seg. %, errors"};
}

std::vector<std::string> row(const VariantScore& s) {
  PaperRow p{};
  std::string paper = "—";
  if (paperRow(s.variant, p)) {
    char b[160];
    std::snprintf(b, sizeof b, "%.2f, %.2f ± %.2f, %.3g ± %.3g, %d/30", p.time_s, p.plane_mean, p.plane_std, p.seg_mean,
                  p.seg_std, p.errors);
    paper = b;
  }
  return {s.variant,
          num(s.time_ms.mean, 1) + " (" + num(s.time_ms.median, 1) + ")",
          pm(s.angle_deg, 3),
          pm(s.offset_mm, 2),
          pm(s.seg_index_pct, 3),
          std::to_string(s.errors) + "/" + std::to_string(s.frames.size()),
          std::to_string(s.lost),
          pm(s.pose_err_mm, 2),
          pm(s.odom_err_mm, 2),
          pm(s.ransac_angle_deg, 3),
          pm(s.ransac_seg_index_pct, 3),
          paper};
}

}  // namespace

std::string table1Text(const std::vector<VariantScore>& scores, const std::string& dataset) {
  std::ostringstream out;
  out << "Table 1 on " << dataset << " (exact ground truth unless marked RANSAC-GT; paper figures last)\n";
  std::vector<std::vector<std::string>> rows{header()};
  for (const auto& s : scores) rows.push_back(row(s));
  std::vector<std::size_t> w(rows[0].size(), 0);
  for (const auto& r : rows)
    for (std::size_t i = 0; i < r.size(); ++i) w[i] = std::max(w[i], r[i].size());
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) out << (i ? "  " : "") << r[i] << std::string(w[i] - r[i].size(), ' ');
    out << "\n";
  }
  return out.str();
}

std::string table1Markdown(const std::vector<VariantScore>& scores, const std::string& dataset) {
  std::ostringstream out;
  out << "# Table 1 on `" << dataset << "`\n\nExact ground truth from the simulator unless marked RANSAC-GT (the "
      << "paper's own: RANSAC planar matching on each frame). Plane displacement: angle between normals and offset "
      << "at the wall's centre. Segmentation index: % of ground-truth wall and obstacle points misclassified. "
      << "Errors: frames with a visible obstacle (>= 200 points) unmatched or a primitive matching nothing.\n\n|";
  for (const auto& h : header()) out << " " << h << " |";
  out << "\n|";
  for (std::size_t i = 0; i < header().size(); ++i) out << "---|";
  out << "\n";
  for (const auto& s : scores) {
    out << "|";
    for (const auto& c : row(s)) out << " " << c << " |";
    out << "\n";
  }
  return out.str();
}

void writeBenchJson(const std::string& path, const std::vector<VariantScore>& scores, const std::string& dataset) {
  using nlohmann::json;
  auto st = [](const Stat& s) {
    auto f = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
    return json{{"mean", f(s.mean)}, {"std", f(s.std)}, {"median", f(s.median)}, {"max", f(s.max)}, {"n", s.n}};
  };
  auto f = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  json j;
  j["dataset"] = dataset;
  j["variants"] = json::array();
  for (const auto& s : scores) {
    json v;
    v["variant"] = s.variant;
    v["summary"] = {{"time_ms", st(s.time_ms)}, {"angle_deg", st(s.angle_deg)}, {"offset_mm", st(s.offset_mm)},
                    {"seg_index_pct", st(s.seg_index_pct)}, {"pose_err_mm", st(s.pose_err_mm)},
                    {"pose_err_deg", st(s.pose_err_deg)}, {"odom_err_mm", st(s.odom_err_mm)},
                    {"ransac_angle_deg", st(s.ransac_angle_deg)}, {"ransac_offset_mm", st(s.ransac_offset_mm)},
                    {"ransac_seg_index_pct", st(s.ransac_seg_index_pct)}, {"errors", s.errors}, {"lost", s.lost},
                    {"feedback", s.feedback}, {"frames", s.frames.size()},
                    {"worst_pose_excess_mm", f(s.worst_pose_excess_mm)}};
    PaperRow p{};
    if (paperRow(s.variant, p))
      v["paper"] = {{"time_s", p.time_s}, {"plane_mean", p.plane_mean}, {"plane_std", p.plane_std},
                    {"seg_mean", p.seg_mean}, {"seg_std", p.seg_std}, {"errors", p.errors}};
    v["frames"] = json::array();
    for (const auto& fr : s.frames) {
      v["frames"].push_back({{"index", fr.index}, {"status", fr.status}, {"time_ms", fr.time_ms},
                             {"stages_ms", fr.stages_ms}, {"angle_deg", f(fr.angle_deg)}, {"offset_mm", f(fr.offset_mm)},
                             {"seg_index_pct", f(fr.seg_index_pct)}, {"pose_err_mm", f(fr.pose_err_mm)},
                             {"pose_err_deg", f(fr.pose_err_deg)}, {"odom_err_mm", f(fr.odom_err_mm)},
                             {"odom_err_deg", f(fr.odom_err_deg)}, {"obstacles", fr.obstacles},
                             {"cylinders", fr.cylinders}, {"obstacles_missed", fr.obstacles_missed},
                             {"obstacles_spurious", fr.obstacles_spurious},
                             {"ransac_angle_deg", f(fr.ransac_angle_deg)}, {"ransac_offset_mm", f(fr.ransac_offset_mm)},
                             {"ransac_seg_index_pct", f(fr.ransac_seg_index_pct)}});
    }
    j["variants"].push_back(v);
  }
  if (fs::path(path).has_parent_path()) fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path, std::ios::trunc);
  out << j.dump(1) << "\n";
  if (!out) throw IoError(path + ": cannot write");
}

void writeBenchReport(const std::string& folder, const std::vector<VariantScore>& scores, const std::string& dataset) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw IoError(folder + ": cannot create the report folder (" + ec.message() + ")");
  writeBenchJson((fs::path(folder) / "bench.json").string(), scores, dataset);
  std::ofstream md((fs::path(folder) / "table1.md").string(), std::ios::trunc);
  md << table1Markdown(scores, dataset);
  if (!md) throw IoError(folder + "/table1.md: cannot write");
}

}  // namespace demoseg::eval
