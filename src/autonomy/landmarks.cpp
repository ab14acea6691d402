#include "demoseg/autonomy/landmarks.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "demoseg/core/error.hpp"

namespace demoseg::autonomy {

void TubeCheckParams::validate() const {
  const auto fail = [](const std::string& what) { throw ParameterError("TubeCheckParams: " + what); };
  if (!(sample_step_m > 0)) fail("sample_step_m must be > 0");
  if (!(end_margin_m >= 0)) fail("end_margin_m must be >= 0");
  if (min_samples < 1) fail("min_samples must be >= 1");
  if (!(max_contradicted > 0 && max_contradicted < 1)) fail("max_contradicted must be in (0, 1)");
  if (!(max_contradicted_shifted >= 0 && max_contradicted_shifted <= max_contradicted))
    fail("max_contradicted_shifted must be in [0, max_contradicted]");
  if (!(search_m >= 0)) fail("search_m must be >= 0");
  if (!(search_step_m > 0)) fail("search_step_m must be > 0");
  if (!(refine_m >= 0 && refine_m <= search_m)) fail("refine_m must be in [0, search_m]");
}

TubeCheck checkTubes(const DepthImage& depth, const CameraIntrinsics& camera, const Pose& T_model_cam,
                     const std::vector<robot::Capsule>& tubes_model, const TubeCheckParams& params,
                     const Eigen::Vector3d& shift_model, const Eigen::Vector3d& across_of) {
  TubeCheck out;
  if (depth.width <= 0 || depth.height <= 0) return out;
  const Pose T_cam_model = T_model_cam.inverse();
  for (const robot::Capsule& t : tubes_model) {
    const Eigen::Vector3d axis = t.b - t.a;
    const double len = axis.norm();
    const double margin = std::max(params.end_margin_m, 2 * t.radius);
    if (!(len > 2 * margin) || !(t.radius > 0)) continue;
    const Eigen::Vector3d dir = axis / len;
    // A slide along a tube keeps its axis on it: only tubes across the direction asked about tell.
    if (!across_of.isZero() && std::abs(dir.dot(across_of.normalized())) > std::cos(M_PI / 4)) continue;
    // The decision depth: half-way between the tube's front (0) and the wall it stands on (at least two radii
    // behind the front), and never under 8 mm, several times the sensor's noise at working range.
    const double cut = std::max(t.radius, 0.008);
    for (double s = margin; s <= len - margin + 1e-9; s += params.sample_step_m) {
      const Eigen::Vector3d c = T_cam_model * (t.a + s * dir + shift_model);
      const double range = c.norm();
      if (!(c.z() > 0.1) || range <= t.radius) continue;
      const int u = int(std::lround(camera.fx * c.x() / c.z() + camera.cx));
      const int v = int(std::lround(camera.fy * c.y() / c.z() + camera.cy));
      if (u < 0 || v < 0 || u >= depth.width || v >= depth.height) continue;
      const std::uint16_t raw = depth.at(u, v);
      if (raw == 0) continue;
      // The ray through the axis meets the tube's surface a radius before the axis.
      const double expected = c.z() * (1.0 - t.radius / range);
      const double d = raw / camera.depth_scale - expected;
      if (d > cut) {
        ++out.contradict;
        out.score -= 1.0;
      } else if (d < -cut) {
        ++out.occluded;
      } else {
        ++out.agree;
        // Peaked where the axis is: a pixel a lateral offset x off it sees the surface about x^2 / 2r deeper.
        out.score += 1.0 - std::abs(d) / cut;
      }
    }
  }
  return out;
}

TubeVerdict verifyOnTubes(const DepthImage& depth, const CameraIntrinsics& camera, const Pose& T_model_cam,
                          const std::vector<robot::Capsule>& tubes_model, const Eigen::Vector3d& along_model,
                          const TubeCheckParams& params, bool refine) {
  params.validate();
  if (!along_model.allFinite() || along_model.norm() < 1e-9)
    throw ParameterError("verifyOnTubes: the along-wall direction must be a finite non-zero vector");
  const Eigen::Vector3d e = along_model.normalized();
  TubeVerdict v;
  v.at_pose = checkTubes(depth, camera, T_model_cam, tubes_model, params, Eigen::Vector3d::Zero(), e);
  v.at_shift = v.at_pose;
  v.evidence = v.at_pose.evaluable() >= params.min_samples;
  v.consistent = !v.evidence || v.at_pose.contradictedFraction() <= params.max_contradicted;
  if (!v.evidence || (v.consistent && !(refine && params.refine_m > 0))) return v;
  // The shift: the highest score (of equals, the smallest: periodic tubes aside, the nearest alignment is the
  // one the odometry's bound allows), then the middle of the run of shifts around it that the tubes accept.
  // Every shift within a tube's radius of the right one keeps the axis pixels on it, and the score's sum
  // leans toward shifts where fewer samples fall in the projector's shadow: the big wall's seed 20 took the
  // edge of that run, 11 mm past the slide, where the middle is within 1 mm.
  const double range = v.consistent ? params.refine_m : params.search_m;
  const int n = int(std::floor(range / params.search_step_m + 1e-9));
  std::vector<TubeCheck> at(std::size_t(2 * n + 1));
  const auto check = [&](int k) -> const TubeCheck& { return at[std::size_t(k + n)]; };
  for (int k = -n; k <= n; ++k) {
    at[std::size_t(k + n)] = k == 0 ? v.at_pose : checkTubes(depth, camera, T_model_cam, tubes_model, params, k * params.search_step_m * e, e);
  }
  int best = 0;
  for (int k = 1; k <= n; ++k) {
    for (int j : {k, -k}) {
      if (check(j).score > check(best).score) best = j;
    }
  }
  const auto accepted = [&](int k) {
    return check(k).evaluable() >= params.min_samples &&
           check(k).contradictedFraction() <= params.max_contradicted_shifted;
  };
  bool agrees = best != 0 && accepted(best);
  if (agrees) {
    int lo = best, hi = best;
    while (lo > -n && accepted(lo - 1)) --lo;
    while (hi < n && accepted(hi + 1)) ++hi;
    const int mid = (lo + hi) / 2;
    agrees = mid != 0;
    v.shift_m = mid * params.search_step_m;
    v.at_shift = check(mid);
  }
  (v.consistent ? v.refined : v.relocalised) = agrees;
  if (!agrees) {
    v.shift_m = 0;
    v.at_shift = v.at_pose;
  }
  return v;
}

}  // namespace demoseg::autonomy
