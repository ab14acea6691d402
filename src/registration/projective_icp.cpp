// Point-to-plane ICP with projective data association and an odometry prior (MAP estimate).
//
// Why projective association: the frames are organized depth images, so a source point's correspondence is
// the target pixel it projects to (KinectFusion's association), found in O(1) instead of a kd-tree query.
// Why the prior: a wall is a plane, and point-to-plane ICP on a plane cannot observe the slide along it or
// the spin about its normal; only the obstacles and the wall's edges pin those. Weighting every residual by
// the sensor's noise model and adding the odometry as a Gaussian prior lets the data decide where it is
// informative and keeps the odometry where it is not (DESIGN.md; issue 4 item 3).
#include <chrono>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "builtin.hpp"

namespace demoseg {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

enum class Assoc { NotProjectable, NoTarget, NoNormal, Gated, Ok };

// Finds the target point (and its normal) nearest to `p` (in target coordinates) among the 3x3 level pixels
// around its projection.
Assoc associate(const ScanView& tgt, const Eigen::Vector3f& p, float gate_m, Eigen::Vector3f& q, Eigen::Vector3f& n) {
  if (!(p.z() > 1e-3f)) return Assoc::NotProjectable;
  const float s = static_cast<float>(tgt.level_scale);
  const float u = static_cast<float>(tgt.camera.fx * p.x() / p.z() + tgt.camera.cx) / s;
  const float v = static_cast<float>(tgt.camera.fy * p.y() / p.z() + tgt.camera.cy) / s;
  const int U = static_cast<int>(std::lround(u)), V = static_cast<int>(std::lround(v));
  if (U < 0 || V < 0 || U >= tgt.level_width || V >= tgt.level_height) return Assoc::NotProjectable;
  float best = gate_m * gate_m;
  bool any = false, any_normal = false, found = false;
  for (int dv = -1; dv <= 1; ++dv) {
    const int y = V + dv;
    if (y < 0 || y >= tgt.level_height) continue;
    for (int du = -1; du <= 1; ++du) {
      const int x = U + du;
      if (x < 0 || x >= tgt.level_width) continue;
      const std::size_t i = static_cast<std::size_t>(y) * tgt.level_width + x;
      const Eigen::Vector3f& t = tgt.level_points[i];
      if (!ScanView::valid(t)) continue;
      any = true;
      if (!ScanView::valid(tgt.level_normals[i])) continue;
      any_normal = true;
      const float d2 = (t - p).squaredNorm();
      if (d2 < best) {
        best = d2;
        q = t;
        n = tgt.level_normals[i];
        found = true;
      }
    }
  }
  if (found) return Assoc::Ok;
  if (!any) return Assoc::NoTarget;
  return any_normal ? Assoc::Gated : Assoc::NoNormal;
}

Pose applyLeft(const Vector6d& xi, const Pose& T) {
  const Eigen::Vector3d w = xi.tail<3>();
  const double a = w.norm();
  const Eigen::Matrix3d R = a > 1e-12 ? Eigen::AngleAxisd(a, w / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
  Pose out = Pose::Identity();
  out.linear() = R * T.linear();
  out.translation() = R * T.translation() + xi.head<3>();
  return out;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

struct Accumulated {
  Matrix6d H = Matrix6d::Zero();
  Vector6d g = Vector6d::Zero();
  double sse = 0.0;
  std::size_t inliers = 0, projectable = 0, overlapping = 0, candidates = 0;
};

Accumulated accumulate(const ScanView& src, const ScanView& tgt, const Pose& T, const RegistrationParams& p,
                       float gate_m) {
  Accumulated acc;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  for (const Eigen::Vector3f& ps : src.samples) {
    const Eigen::Vector3f pt = R * ps + t;
    Eigen::Vector3f q = Eigen::Vector3f::Zero(), n = Eigen::Vector3f::Zero();
    // The gate never closes below the sensor's own noise at that depth (far points are noisier).
    const float gate = std::max(gate_m, static_cast<float>(6.0 * p.noise.sigma(pt.z())));
    const Assoc a = associate(tgt, pt, gate, q, n);
    if (a == Assoc::NotProjectable) continue;
    ++acc.projectable;
    if (a == Assoc::NoTarget) continue;
    ++acc.overlapping;
    if (a == Assoc::NoNormal) continue;
    ++acc.candidates;
    if (a != Assoc::Ok) continue;
    const double r = n.dot(pt - q);
    const double sigma = p.noise.sigma(q.z());
    const double k = p.robust_k_sigma * sigma;
    if (std::abs(r) > 3.0 * k) continue;  // beyond the robust kernel's reach: a changed or occluded surface
    const double huber = std::abs(r) <= k ? 1.0 : k / std::abs(r);
    const double w = huber / (sigma * sigma);
    Vector6d J;
    J.head<3>() = n.cast<double>();
    J.tail<3>() = pt.cast<double>().cross(n.cast<double>());
    acc.H.noalias() += w * J * J.transpose();
    acc.g.noalias() += w * J * r;
    acc.sse += r * r;
    ++acc.inliers;
  }
  return acc;
}

class ProjectiveIcp final : public Refiner {
 public:
  explicit ProjectiveIcp(const RegistrationParams& p) : p_(p) {}
  std::string name() const override { return "projective-icp"; }

  RefineResult refine(const ScanView& src, const ScanView& tgt, const Pose& init, const PosePrior* prior) override {
    const auto t0 = std::chrono::steady_clock::now();
    RefineResult res;
    Pose T = init;
    double gate = p_.icp_max_correspondence_m;
    int it = 0;
    bool converged = false;
    for (; it < p_.icp_max_iterations; ++it) {
      Accumulated acc = accumulate(src, tgt, T, p_, static_cast<float>(gate));
      if (acc.inliers < 6 && !prior) {
        res.message = "too few correspondences (" + std::to_string(acc.inliers) + ")";
        break;
      }
      Matrix6d H = acc.H;
      Vector6d g = acc.g;
      if (prior) {
        Eigen::Matrix<double, 6, 6> Jp = Matrix6d::Identity();
        Jp.block<3, 3>(0, 3) = -skew(T.translation());
        Vector6d e;
        e.head<3>() = T.translation() - prior->mean.translation();
        const Eigen::AngleAxisd aa(T.linear() * prior->mean.linear().transpose());
        e.tail<3>() = aa.angle() * aa.axis();
        H += Jp.transpose() * prior->information * Jp;
        g += Jp.transpose() * prior->information * e;
      }
      // Levenberg-style damping keeps the step finite when the problem is degenerate and there is no prior.
      H.diagonal().array() += 1e-9 * (H.diagonal().maxCoeff() + 1.0);
      const Vector6d xi = -H.ldlt().solve(g);
      if (!xi.allFinite()) {
        res.message = "singular normal equations";
        break;
      }
      T = applyLeft(xi, T);
      res.hessian = acc.H;
      const bool small = xi.head<3>().norm() < p_.icp_convergence_translation_m &&
                         xi.tail<3>().norm() < p_.icp_convergence_rotation_rad;
      if (gate <= p_.icp_min_correspondence_m && small) {
        converged = true;
        ++it;
        break;
      }
      gate = std::max(p_.icp_min_correspondence_m, gate * 0.6);
    }
    RefineResult eval = evaluateAlignment(src, tgt, T, p_, p_.icp_min_correspondence_m);
    eval.T_target_source = T;
    eval.iterations = it;
    eval.converged = converged;
    eval.hessian = res.hessian;
    eval.message = res.message;
    eval.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return eval;
  }

 private:
  RegistrationParams p_;
};

}  // namespace

RefineResult evaluateAlignment(const ScanView& src, const ScanView& tgt, const Pose& T, const RegistrationParams& p,
                               double gate_m) {
  const Accumulated acc = accumulate(src, tgt, T, p, static_cast<float>(gate_m));
  RefineResult r;
  r.T_target_source = T;
  r.inliers = acc.inliers;
  r.rmse_m = acc.inliers ? std::sqrt(acc.sse / acc.inliers) : 0.0;
  r.inlier_fraction = acc.candidates ? static_cast<double>(acc.inliers) / acc.candidates : 0.0;
  r.overlap_fraction = src.samples.empty() ? 0.0 : static_cast<double>(acc.overlapping) / src.samples.size();
  r.hessian = acc.H;
  return r;
}

namespace detail {
std::unique_ptr<Refiner> makeProjectiveIcp(const RegistrationParams& p) { return std::make_unique<ProjectiveIcp>(p); }
}  // namespace detail

}  // namespace demoseg
