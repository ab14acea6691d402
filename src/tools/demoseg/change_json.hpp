#pragma once
// JSON of a change-detection result, shared by `demoseg diff` and `demoseg progress` (issue 5's fields).
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "demoseg/change/diff.hpp"
#include "demoseg/core/error.hpp"

namespace demoseg::tool {

inline nlohmann::json changeJson(const change::DiffResult& r) {
  nlohmann::json regions = nlohmann::json::array();
  for (const auto& g : r.regions)
    regions.push_back({{"area_m2", g.area_m2},
                       {"centroid", {g.centroid.x(), g.centroid.y(), g.centroid.z()}},
                       {"removed_voxels", g.removed_voxels},
                       {"new_voxels", g.new_voxels},
                       {"volume_convex_m3", g.volume_convex_m3},
                       {"volume_concave_m3", g.volume_concave_m3},
                       {"volume_25d_m3", g.volume_25d_m3},
                       {"alpha_m2", g.alpha_m2},
                       {"max_depth_m", g.max_depth_m},
                       {"relevel", change::toString(g.relevel)},
                       {"relevel_cells", g.relevel_cells},
                       {"relevel_offset_m", g.relevel_offset_m},
                       {"relevel_tilt", g.relevel_tilt},
                       {"relevel_rms_m", g.relevel_rms_m}});
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& [k, v] : r.stages_ms) stages[k] = v;
  return {{"status", change::toString(r.status)},
          {"area_m2", r.area_m2},
          {"regions", regions},
          {"volume_convex_m3", r.volume_convex_m3},
          {"volume_concave_m3", r.volume_concave_m3},
          {"volume_25d_m3", r.volume_25d_m3},
          {"changed_voxels", r.changed_voxels},
          {"before_points", r.before_points},
          {"after_points", r.after_points},
          {"unobserved_points", r.unobserved},
          {"time_ms", r.time_ms},
          {"stages_ms", stages}};
}

inline void writeJson(const std::string& path, const nlohmann::json& j) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw OutputError(path + ": cannot write the JSON output");
  out << j.dump(1) << "\n";
  if (!out) throw OutputError(path + ": write failed");
}

}  // namespace demoseg::tool
