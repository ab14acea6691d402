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
};

/// `truth` may be null (then the truth fields stay -1).
DemolitionSummary summarize(const DemolitionReport& report, const GroundTruth* truth);

/// Writes log.json, summary.json, report.md, progress.png and final.png into `dir` (created if missing).
/// `title` heads report.md (the scenario and seed). Throws IoError naming the file that failed.
void writeRunFolder(const std::string& dir, const DemolitionReport& report, const DemolitionSummary& summary,
                    const std::string& title);

}  // namespace demoseg::autonomy
