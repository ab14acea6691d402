#include "demoseg/eval/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <nlohmann/json.hpp>

#include "demoseg/core/error.hpp"
#include "demoseg/io/plot.hpp"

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

std::string speedTableText(const std::vector<VariantScore>& scores) {
  std::ostringstream out;
  auto num = [](double x, int prec) {
    std::ostringstream o;
    if (std::isfinite(x)) o << std::fixed << std::setprecision(prec) << x; else o << "-";
    return o.str();
  };
  std::vector<std::vector<std::string>> rows;
  rows.push_back({"pipeline", "threads", "median ms", "p95 ms", "io ms", "seg %", "angle deg", "offset mm", "pose mm",
                  "errors", "lost", "x vs " + (scores.empty() ? std::string("-") : scores.front().variant)});
  for (const auto& s : scores) {
    const double ratio = scores.front().time_ms.median > 0 ? s.time_ms.median / scores.front().time_ms.median : NAN;
    rows.push_back({s.variant, std::to_string(s.threads), num(s.time_ms.median, 2), num(s.time_ms.p95, 2),
                    num(s.io_ms.median, 2), num(s.seg_index_pct.mean, 3), num(s.angle_deg.mean, 3),
                    num(s.offset_mm.mean, 2), num(s.pose_err_mm.mean, 2), std::to_string(s.errors),
                    std::to_string(s.lost), num(ratio, 1)});
  }
  std::vector<std::size_t> width(rows.front().size(), 0);
  for (const auto& r : rows)
    for (std::size_t i = 0; i < r.size(); ++i) width[i] = std::max(width[i], r[i].size());
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) out << (i ? "  " : "") << std::setw(static_cast<int>(width[i])) << r[i];
    out << "\n";
  }
  out << "(seg %, angle, offset, pose: means over the frames, against the exact ground truth; the last column is each "
         "median over the first row's)\n";
  for (const auto& s : scores) {
    out << "stages of " << s.variant << " (median / p95 ms):";
    for (const auto& [name, st] : s.stages_ms) out << "  " << name << " " << num(st.median, 2) << "/" << num(st.p95, 2);
    out << "\n";
  }
  return out.str();
}

void writeBenchJson(const std::string& path, const std::vector<VariantScore>& scores, const std::string& dataset) {
  using nlohmann::json;
  auto st = [](const Stat& s) {
    auto f = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
    return json{{"mean", f(s.mean)}, {"std", f(s.std)}, {"median", f(s.median)}, {"p95", f(s.p95)},
                {"max", f(s.max)}, {"n", s.n}};
  };
  auto f = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  json j;
  j["dataset"] = dataset;
  j["variants"] = json::array();
  for (const auto& s : scores) {
    json v;
    v["variant"] = s.variant;
    json stages = json::object();
    for (const auto& [name, stat] : s.stages_ms) stages[name] = st(stat);
    v["threads"] = s.threads;
    v["stages_ms"] = stages;
    v["summary"] = {{"time_ms", st(s.time_ms)}, {"io_ms", st(s.io_ms)}, {"angle_deg", st(s.angle_deg)}, {"offset_mm", st(s.offset_mm)},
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
      v["frames"].push_back({{"index", fr.index}, {"status", fr.status}, {"time_ms", fr.time_ms}, {"io_ms", fr.io_ms},
                             {"stages_ms", fr.stages_ms}, {"icp_iterations", fr.icp_iterations}, {"angle_deg", f(fr.angle_deg)}, {"offset_mm", f(fr.offset_mm)},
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
  if (!out) throw OutputError(path + ": cannot write");
}

void writeBenchReport(const std::string& folder, const std::vector<VariantScore>& scores, const std::string& dataset) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw OutputError(folder + ": cannot create the report folder (" + ec.message() + ")");
  writeBenchJson((fs::path(folder) / "bench.json").string(), scores, dataset);
  std::ofstream md((fs::path(folder) / "table1.md").string(), std::ios::trunc);
  md << table1Markdown(scores, dataset);
  if (!md) throw OutputError(folder + "/table1.md: cannot write");

  const VariantScore* refined = nullptr;
  const VariantScore* naive = nullptr;
  for (const auto& s : scores) {
    if (s.variant == "odom-refined") refined = &s;
    if (s.variant == "odom-naive-nofeedback") naive = &s;
  }
  auto series = [](const VariantScore& s, double FrameScore::*m, const std::string& name, io::Rgb colour, bool dashed) {
    io::Series out;
    out.name = name;
    out.colour = colour;
    out.dashed = dashed;
    out.marker_px = 4;
    for (const auto& f : s.frames) {
      out.x.push_back(static_cast<double>(f.index));
      out.y.push_back(f.*m);
    }
    return out;
  };
  const auto path = [&](const char* name) { return (fs::path(folder) / name).string(); };
  if (refined && naive) {
    // Fig. 9 of the paper: refined dashed, naive (both without feedback) solid.
    const io::Rgb blue{31, 119, 180}, red{214, 39, 40};
    io::PlotSpec spec;
    spec.xlabel = "frame";
    spec.title = "Fig. 9a: plane displacement (angle) on " + dataset;
    spec.ylabel = "angle between normals (deg)";
    spec.ymin = 0.0;
    io::writeLinePlot(path("fig9_plane_angle.png"), spec,
                      {series(*naive, &FrameScore::angle_deg, "naive, no feedback", red, false),
                       series(*refined, &FrameScore::angle_deg, "refined", blue, true)});
    spec.title = "Fig. 9a': plane displacement (offset at the wall centre) on " + dataset;
    spec.ylabel = "offset (mm)";
    io::writeLinePlot(path("fig9_plane_offset.png"), spec,
                      {series(*naive, &FrameScore::offset_mm, "naive, no feedback", red, false),
                       series(*refined, &FrameScore::offset_mm, "refined", blue, true)});
    spec.title = "Fig. 9b: segmentation index on " + dataset;
    spec.ylabel = "misclassified wall + obstacle points (%)";
    io::writeLinePlot(path("fig9_segmentation.png"), spec,
                      {series(*naive, &FrameScore::seg_index_pct, "naive, no feedback", red, false),
                       series(*refined, &FrameScore::seg_index_pct, "refined", blue, true)});
  }
  if (!scores.empty()) {
    io::PlotSpec spec;
    spec.title = "camera pose error against the true pose (frame k -> 0) on " + dataset;
    spec.xlabel = "frame";
    spec.ylabel = "translation error (mm)";
    spec.ymin = 0.0;
    std::vector<io::Series> ss;
    for (std::size_t i = 0; i < scores.size(); ++i)
      ss.push_back(series(scores[i], &FrameScore::pose_err_mm, scores[i].variant, io::seriesColour(i), false));
    ss.push_back(series(scores[0], &FrameScore::odom_err_mm, "odometry alone", io::Rgb{90, 90, 90}, true));
    io::writeLinePlot(path("pose_error.png"), spec, ss);
  }
}

RgbImage renderSegmentation(const FrameResult& r, const CameraIntrinsics& c, const RgbImage* rgb) {
  const int W = r.labels.width, H = r.labels.height;
  RgbImage img(W, H, 3, 0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      io::Rgb base = rgb ? io::getPixel(*rgb, u, v) : io::Rgb{160, 160, 160};
      const std::uint8_t l = r.labels.at(u, v);
      io::Rgb out = base;
      if (l == kObstacle) out = io::blend(base, io::Rgb{255, 30, 30}, 0.65);
      else if (l == kOther) out = io::blend(base, io::Rgb{0, 0, 0}, 0.55);
      else if (l == kNoReading) out = io::Rgb{0, 0, 0};
      else out = io::blend(base, io::Rgb{60, 140, 255}, 0.15);
      io::setPixel(img, u, v, out);
    }
  auto project = [&](const Eigen::Vector3d& p, double& u, double& v) {
    if (p.z() <= 1e-3) return false;
    u = c.fx * p.x() / p.z() + c.cx;
    v = c.fy * p.y() / p.z() + c.cy;
    return true;
  };
  const io::Rgb yellow{255, 220, 0};
  for (const auto& o : r.obstacles) {
    if (o.type != Obstacle::Type::Cylinder) continue;
    const Cylinder& cy = o.cylinder;
    const Eigen::Vector3d side = cy.direction.cross(cy.point).normalized() * cy.radius;
    for (const Eigen::Vector3d off : {Eigen::Vector3d(Eigen::Vector3d::Zero()), Eigen::Vector3d(side), Eigen::Vector3d(-side)}) {
      double u0, v0, u1, v1;
      if (project(cy.point + off - 0.5 * cy.length * cy.direction, u0, v0) &&
          project(cy.point + off + 0.5 * cy.length * cy.direction, u1, v1))
        io::drawLine(img, u0, v0, u1, v1, yellow, off.isZero() ? 1.0 : 2.0);
    }
    double u, v;
    if (project(cy.point, u, v)) {
      char b[64];
      std::snprintf(b, sizeof b, "r=%.1f cm", cy.radius * 100);
      io::drawLabel(img, static_cast<int>(u) + 6, static_cast<int>(v) - 6, b, io::Rgb{0, 0, 0}, yellow, 1);
    }
  }
  char b[96];
  std::snprintf(b, sizeof b, "frame %zu  %s  %zu obstacles", r.index, toString(r.status), r.obstacles.size());
  io::drawLabel(img, 6, 6, b, io::Rgb{255, 255, 255}, io::Rgb{0, 0, 0}, 2);
  return img;
}

}  // namespace demoseg::eval
