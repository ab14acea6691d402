#include "demoseg/hri/wall.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>

#include "demoseg/core/error.hpp"

namespace demoseg::hri {

std::optional<Plane> fitPlane(const std::vector<Eigen::Vector3d>& pts, double* rms_m) {
  if (pts.size() < 3) return std::nullopt;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  // A line of points (or one point) has two vanishing eigenvalues: no plane.
  if (!(es.eigenvalues()[1] > 1e-12 * std::max(1.0, es.eigenvalues()[2]))) return std::nullopt;
  const Eigen::Vector3d n = es.eigenvectors().col(0).normalized();
  Plane plane = Plane(n, -n.dot(mean)).orientedToward(Eigen::Vector3d::Zero());
  if (rms_m) *rms_m = std::sqrt(std::max(0.0, es.eigenvalues()[0]) / static_cast<double>(pts.size()));
  return plane;
}

void DepthWallParams::validate() const {
  if (!(patch_radius_m > 0 && plane_tolerance_m > 0 && behind_tolerance_m > 0 && front_tolerance_m >= 0))
    throw ParameterError("hri::DepthWallParams: radii and tolerances must be positive");
}

DepthWall::DepthWall(const DepthImage& depth, const CameraIntrinsics& camera, const DepthWallParams& params)
    : depth_(&depth), camera_(camera), params_(params) {
  params_.validate();
}

std::optional<Eigen::Vector3d> DepthWall::reading(int u, int v) const {
  if (u < 0 || v < 0 || u >= depth_->width || v >= depth_->height) return std::nullopt;
  const std::uint16_t raw = depth_->at(u, v);
  if (raw == 0) return std::nullopt;
  const double z = raw / camera_.depth_scale;
  return Eigen::Vector3d((u - camera_.cx) * z / camera_.fx, (v - camera_.cy) * z / camera_.fy, z);
}

std::vector<Eigen::Vector3d> DepthWall::patch(const Eigen::Vector3d& c) const {
  std::vector<Eigen::Vector3d> pts;
  if (!(c.z() > 0)) return pts;
  const double uc = camera_.fx * c.x() / c.z() + camera_.cx, vc = camera_.fy * c.y() / c.z() + camera_.cy;
  const int r = std::max(2, static_cast<int>(std::lround(params_.patch_radius_m * camera_.fx / c.z())));
  const int step = std::max(1, r / 12);
  for (int v = static_cast<int>(vc) - r; v <= static_cast<int>(vc) + r; v += step) {
    for (int u = static_cast<int>(uc) - r; u <= static_cast<int>(uc) + r; u += step) {
      const auto q = reading(u, v);
      if (q && (*q - c).norm() <= params_.patch_radius_m) pts.push_back(*q);
    }
  }
  return pts;
}

std::optional<Plane> DepthWall::planeThrough(const std::vector<Eigen::Vector3d>& points) const {
  // Local planes around each point; the consensus is the one most points lie on; it is refitted to the
  // readings of every agreeing patch that lie on it.
  std::vector<std::vector<Eigen::Vector3d>> patches;
  std::optional<Plane> best;
  std::size_t best_votes = 0;
  for (const auto& c : points) {
    patches.push_back(patch(c));
    const auto local = fitPlane(patches.back());
    if (!local) continue;
    std::size_t votes = 0;
    for (const auto& q : points) votes += std::abs(local->signedDistance(q)) <= params_.plane_tolerance_m;
    if (votes > best_votes) {
      best_votes = votes;
      best = local;
    }
  }
  if (!best) return std::nullopt;
  std::vector<Eigen::Vector3d> on;
  for (const auto& pts : patches)
    for (const auto& q : pts)
      if (std::abs(best->signedDistance(q)) <= 0.5 * params_.plane_tolerance_m) on.push_back(q);
  if (auto refit = fitPlane(on)) best = refit;
  for (const auto& q : points)
    if (std::abs(best->signedDistance(q)) > params_.plane_tolerance_m) return std::nullopt;
  return best;
}

WallCheck DepthWall::check(const Eigen::Vector3d& p, const Plane& plane) const {
  if (!(p.z() > 0)) return WallCheck::Off;
  const double uf = camera_.fx * p.x() / p.z() + camera_.cx, vf = camera_.fy * p.y() / p.z() + camera_.cy;
  const int u = static_cast<int>(std::lround(uf)), v = static_cast<int>(std::lround(vf));
  if (u < 0 || v < 0 || u >= depth_->width || v >= depth_->height) return WallCheck::Off;
  // Majority over the 3x3 neighbourhood: a single dropout or an edge pixel does not decide.
  int on = 0, off = 0;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      const auto q = reading(u + du, v + dv);
      if (!q) continue;
      const double s = plane.signedDistance(*q);
      if (s < -params_.behind_tolerance_m) ++off;
      else if (s <= params_.front_tolerance_m) ++on;
    }
  }
  if (off > on) return WallCheck::Off;
  if (on > 0) return WallCheck::On;
  return WallCheck::Unknown;
}

}  // namespace demoseg::hri
