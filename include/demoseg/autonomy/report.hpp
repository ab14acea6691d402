#pragma once
// The closed loop's outputs (issue 7, item 6): the figures of a run against ground truth, and the run folder
// (log.json, summary.json, report.md, progress.png, final.png). docs/autonomy.md lists every field.
#include <string>

#include "demoseg/autonomy/demolition.hpp"

namespace demoseg::autonomy {

struct DemolitionSummary {
  std::string status, message;
  int collisions = 0;
  int walled_in_pushes = -1;             ///< pushes into a walled-in tube (issue 8), -1 without ground truth
  int removable_bricks = -1, demolished_bricks = -1;  ///< -1 without ground truth
  std::vector<std::pair<int, double>> standing_removable;  ///< GroundTruth::standingRemovable at the end
  double demolished_fraction = 0;        ///< demolished / removable
  double progress = 0, true_progress = -1;
  double progress_error_max_pp = -1;     ///< over every step, |estimated - true| in percentage points
  double push_area_error_max_pct = -1;   ///< over pushes that removed something: |measured - true| / true
  double push_area_error_median_pct = -1;
  double empty_push_area_max_m2 = 0;     ///< largest area measured for a push that truly removed nothing
  int steps = 0, failed_plans = 0;
  double step_time_median_ms = 0, step_time_p95_ms = 0;  ///< perception + planning CPU per push
  double approach_true_error_m = -1, approach_true_error_deg = -1;
  double relocate_true_error_max_m = -1, relocate_true_error_max_deg = -1;
  double relocate_true_along_error_max_m = -1;  ///< the base's true error along the wall, after relocating
  int tube_relocalised = 0, tube_rejected = 0, tube_refined = 0;  ///< DemolitionReport's
};

/// `truth` may be null (then the truth fields stay -1).
DemolitionSummary summarize(const DemolitionReport& report, const GroundTruth* truth);

/// The 3D page's files for one step (`demoseg serve`, issue 8 item 6, docs/serve.md): `dir/STEM.pcd`
/// (binary PCD, fields x y z label, model frame) and `dir/STEM.json` (the step's figures when `step` is given,
/// the wall's face, the fitted tubes, the designated primitives, the camera). The loop writes them as each
/// push is verified, so a page shows the run live. Each goes to a temporary name and is renamed, the JSON
/// last, so a reader that sees the JSON sees the whole step. Throws OutputError naming the file.
void writeScene(const std::string& dir, const std::string& stem, const SceneSnapshot& scene, const StepLog* step,
                double progress, std::optional<double> true_progress);

/// Writes log.json, summary.json, report.md, progress.png and final.png (and final.pcd / final.json, the
/// end's 3D scene, when the report has one) into `dir` (created if missing).
/// `title` heads report.md (the scenario and seed). Throws IoError naming the file that failed.
void writeRunFolder(const std::string& dir, const DemolitionReport& report, const DemolitionSummary& summary,
                    const std::string& title);

}  // namespace demoseg::autonomy
