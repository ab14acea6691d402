#include "demoseg/change/progress.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "demoseg/core/error.hpp"
#include "flat_map.hpp"

namespace demoseg::change {

using detail::CellKey;

void ProgressParams::validate(const std::string& where) const {
  if (!(std::isfinite(cell_m) && cell_m > 0)) {
    std::ostringstream s;
    s << where << ": cell_m = " << cell_m << " is out of range: the map cell must be > 0 m";
    throw ParameterError(s.str());
  }
  if (!(std::isfinite(wall_band_m) && wall_band_m > 0)) {
    std::ostringstream s;
    s << where << ": wall_band_m = " << wall_band_m << " is out of range: must be > 0 m";
    throw ParameterError(s.str());
  }
}

ProgressTracker::ProgressTracker(const Plane& plane0, ProgressParams params)
    : basis_(plane0), plane_(plane0), params_(params) {
  params_.validate("ProgressTracker");
}

std::uint64_t ProgressTracker::key(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d st = basis_.coords(p);
  return CellKey::pack(static_cast<std::int64_t>(std::floor(st.x() / params_.cell_m)),
                       static_cast<std::int64_t>(std::floor(st.y() / params_.cell_m)));
}

void ProgressTracker::setInitial(const Scan& frame0) {
  kind_.clear();
  demolished_.clear();
  face_area_m2_ = 0.0;
  faces_ = true;
  std::size_t wall_cells = 0;
  for (const auto& q : frame0.points) {
    if (!(std::isfinite(q.x()) && std::isfinite(q.y()) && std::isfinite(q.z()))) continue;
    const Eigen::Vector3d p = frame0.T_common_sensor * q.cast<double>();
    const double h = plane_.signedDistance(p);
    if (h > params_.wall_band_m) {
      auto& k = kind_[key(p)];
      if (k == kUnknown) k = kObstacleCell;
    } else if (h >= -params_.wall_band_m) {
      auto& k = kind_[key(p)];
      if (k != kWallCell) {
        k = kWallCell;  // a cell with wall points is wall, even if a tube's edge also projects into it
        ++wall_cells;
      }
    }
  }
  if (wall_cells == 0)
    throw DataError("ProgressTracker: the initial frame has no point within " + std::to_string(params_.wall_band_m) +
                    " m of the wall plane; is the plane in frame 0's coordinates?");
  initial_area_m2_ = static_cast<double>(wall_cells) * params_.cell_m * params_.cell_m;
}

StepProgress ProgressTracker::addStep(const DiffResult& diff, const Pose& T_0_before) {
  StepProgress s;
  s.area_m2 = diff.area_m2;
  for (const auto& c : diff.cells) {
    double& f = demolished_[key(T_0_before * c.center)];
    f = std::min(1.0, f + c.fraction);
  }
  if (diff.face_area_m2 >= 0) face_area_m2_ += diff.face_area_m2;
  else faces_ = false;
  if (faces_) {
    s.cumulative_area_m2 = face_area_m2_;
  } else {
    for (const auto& [k, f] : demolished_) s.cumulative_area_m2 += f * params_.cell_m * params_.cell_m;
  }
  if (initial_area_m2_ > 0) {
    s.fraction = s.area_m2 / initial_area_m2_;
    s.cumulative_fraction = s.cumulative_area_m2 / initial_area_m2_;
  }
  return s;
}

RgbImage ProgressTracker::frontView() const {
  std::int64_t i0 = 0, i1 = 0, j0 = 0, j1 = 0;
  bool any = false;
  auto extend = [&](std::uint64_t k) {
    std::int64_t i, j;
    CellKey::unpack(k, i, j);
    if (!any) i0 = i1 = i, j0 = j1 = j, any = true;
    i0 = std::min(i0, i), i1 = std::max(i1, i), j0 = std::min(j0, j), j1 = std::max(j1, j);
  };
  for (const auto& kv : kind_) extend(kv.first);
  for (const auto& kv : demolished_) extend(kv.first);
  if (!any) return RgbImage(1, 1, 3, 0);
  const int w = static_cast<int>(i1 - i0 + 1), h = static_cast<int>(j1 - j0 + 1);
  const int scale = std::max(1, std::min(8, (400 + w - 1) / w));
  RgbImage img(w * scale, h * scale, 3, 0);
  auto paint = [&](std::uint64_t k, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    std::int64_t i, j;
    CellKey::unpack(k, i, j);
    const int u0 = static_cast<int>(i - i0) * scale, v0 = static_cast<int>(j - j0) * scale;
    for (int v = v0; v < v0 + scale; ++v)
      for (int u = u0; u < u0 + scale; ++u) {
        img.at(u, v, 0) = r, img.at(u, v, 1) = g, img.at(u, v, 2) = b;
      }
  };
  for (const auto& [k, kind] : kind_) {
    if (kind == kWallCell) paint(k, 170, 170, 170);
  }
  for (const auto& [k, f] : demolished_)
    if (f >= 0.5) paint(k, 220, 40, 40);
  for (const auto& [k, kind] : kind_)  // obstacles on top: the planner must see them
    if (kind == kObstacleCell) paint(k, 40, 170, 70);
  return img;
}

}  // namespace demoseg::change
