// Point-to-plane ICP with projective data association and an odometry prior (MAP estimate).
//
// Why projective association: the frames are organized depth images, so a source point's correspondence is
// the target pixel it projects to (KinectFusion's association), found in O(1) instead of a kd-tree query.
// Why the prior: a wall is a plane, and point-to-plane ICP on a plane cannot observe the slide along it or
// the spin about its normal; only the obstacles and the wall's edges pin those. Weighting every residual by
// the sensor's noise model and adding the odometry as a Gaussian prior lets the data decide where it is
// informative and keeps the odometry where it is not (DESIGN.md; issue 4 item 3).
#include <algorithm>
#include <chrono>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "builtin.hpp"

namespace demoseg {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

enum class Assoc { NotProjectable, NoTarget, NoNormal, Gated, Ok };

// The target's level pixels packed with their normals (one cache line holds two), built once per target:
// the refined variant registers every frame against the same one.
struct TargetPixel {
  Eigen::Vector3f p, n;
  int state;  // 0: no reading, 1: a point without a normal, 2: both
};
struct PackedTarget {
  std::uint64_t id = 0;
  int width = 0, height = 0, scale = 1;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  float max_z = 0;  // the deepest reading: a reference cut at a range (the wall and what is before it) ends there
  std::vector<TargetPixel> pixels;
  void build(const ScanView& tgt) {
    id = tgt.id;
    width = tgt.level_width;
    height = tgt.level_height;
    scale = tgt.level_scale;
    fx = static_cast<float>(tgt.camera.fx / scale);
    fy = static_cast<float>(tgt.camera.fy / scale);
    cx = static_cast<float>(tgt.camera.cx / scale);
    cy = static_cast<float>(tgt.camera.cy / scale);
    pixels.resize(tgt.level_points.size());
    const bool normals = tgt.hasNormals();
    max_z = 0;
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      TargetPixel& t = pixels[i];
      t.p = tgt.level_points[i];
      t.n = normals ? tgt.level_normals[i] : ScanView::nanPoint();
      t.state = !ScanView::valid(t.p) ? 0 : (ScanView::valid(t.n) ? 2 : 1);
      if (t.state != 0) max_z = std::max(max_z, t.p.z());
    }
  }
};

// Finds the target point (and its normal) nearest to `p` (in target coordinates) among the 3x3 level pixels
// around its projection.
Assoc associate(const PackedTarget& tgt, const Eigen::Vector3f& p, float gate_m, Eigen::Vector3f& q, Eigen::Vector3f& n) {
  if (!(p.z() > 1e-3f)) return Assoc::NotProjectable;
  const float iz = 1.0f / p.z();
  const float u = tgt.fx * p.x() * iz + tgt.cx, v = tgt.fy * p.y() * iz + tgt.cy;
  if (!(u > -0.5f && v > -0.5f && u < tgt.width - 0.5f && v < tgt.height - 0.5f)) return Assoc::NotProjectable;
  const int U = static_cast<int>(u + 0.5f), V = static_cast<int>(v + 0.5f);
  float best = gate_m * gate_m;
  int any = 0;
  const TargetPixel* found = nullptr;
  const int y0 = std::max(0, V - 1), y1 = std::min(tgt.height - 1, V + 1);
  const int x0 = std::max(0, U - 1), x1 = std::min(tgt.width - 1, U + 1);
  for (int y = y0; y <= y1; ++y) {
    const TargetPixel* row = tgt.pixels.data() + static_cast<std::size_t>(y) * tgt.width;
    for (int x = x0; x <= x1; ++x) {
      const TargetPixel& t = row[x];
      any = std::max(any, t.state);
      if (t.state != 2) continue;
      const float d2 = (t.p - p).squaredNorm();
      if (d2 < best) {
        best = d2;
        found = &t;
      }
    }
  }
  if (found) {
    q = found->p;
    n = found->n;
    return Assoc::Ok;
  }
  if (any == 0) return Assoc::NoTarget;
  return any == 2 ? Assoc::Gated : Assoc::NoNormal;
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
  std::size_t beyond = 0;  // samples deeper than the target's deepest reading by more than the gate
};

Accumulated accumulate(const std::vector<Eigen::Vector3f>& pts, const PackedTarget& tgt, const Pose& T,
                       const RegistrationParams& p, float gate_m, std::size_t stride = 1) {
  Accumulated acc;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const float s1 = static_cast<float>(p.noise.sigmaAt1m());  // sigma(z) = s1 z^2
  const float k_sigma = static_cast<float>(p.robust_k_sigma);
  // The upper triangle of J^T W J only (21 of 36 products), in double: the sums run over thousands of terms.
  double h[21] = {0}, g[6] = {0};
  for (std::size_t i = 0; i < pts.size(); i += stride) {
    const Eigen::Vector3f pt = R * pts[i] + t;
    Eigen::Vector3f q = Eigen::Vector3f::Zero(), n = Eigen::Vector3f::Zero();
    // The gate never closes below the sensor's own noise at that depth (far points are noisier).
    const float gate = std::max(gate_m, 6.0f * s1 * pt.z() * pt.z());
    // Deeper than anything the target holds by more than the gate, a sample is within the gate of no target
    // point whatever pixel it lands on: it cannot pull the pose, and it says nothing about the pose either.
    // A reference cut behind the wall (the autonomy loop's survey) meets these wherever the wall has been
    // demolished since and the room behind shows through; counted as misses, they read as misregistration
    // once most of the wall is down. So they are left out of the overlap and the inlier fractions.
    if (pt.z() > tgt.max_z + gate) {
      ++acc.beyond;
      continue;
    }
    const Assoc a = associate(tgt, pt, gate, q, n);
    if (a == Assoc::NotProjectable) continue;
    ++acc.projectable;
    if (a == Assoc::NoTarget) continue;
    ++acc.overlapping;
    if (a == Assoc::NoNormal) continue;
    ++acc.candidates;
    if (a != Assoc::Ok) continue;
    const float r = n.dot(pt - q);
    const float sigma = s1 * q.z() * q.z();
    const float k = k_sigma * sigma;
    const float ar = std::abs(r);
    if (ar > 3.0f * k) continue;  // beyond the robust kernel's reach: a changed or occluded surface
    const float huber = ar <= k ? 1.0f : k / ar;
    const double w = static_cast<double>(huber / (sigma * sigma));
    const Eigen::Vector3f c = pt.cross(n);
    const double J[6] = {n.x(), n.y(), n.z(), c.x(), c.y(), c.z()};
    int idx = 0;
    for (int i = 0; i < 6; ++i) {
      const double wi = w * J[i];
      for (int j = i; j < 6; ++j) h[idx++] += wi * J[j];
      g[i] += wi * r;
    }
    acc.sse += static_cast<double>(r) * r;
    ++acc.inliers;
  }
  int idx = 0;
  for (int i = 0; i < 6; ++i) {
    acc.g[i] = g[i];
    for (int j = i; j < 6; ++j) acc.H(i, j) = acc.H(j, i) = h[idx++];
  }
  return acc;
}

RefineResult evaluate(const ScanView& src, const PackedTarget& tgt, const Pose& T, const RegistrationParams& p,
                      double gate_m);
RefineResult statistics(const ScanView& src, const Pose& T, const Accumulated& acc);

class ProjectiveIcp final : public Refiner {
 public:
  explicit ProjectiveIcp(const RegistrationParams& p) : p_(p) {}
  std::string name() const override { return "projective-icp"; }
  void setTarget(const ScanView& tgt) override {
    if (target_.id != tgt.id || target_.pixels.size() != tgt.level_points.size()) target_.build(tgt);
  }

  RefineResult refine(const ScanView& src, const ScanView& tgt, const Pose& init, const PosePrior* prior) override {
    const auto t0 = std::chrono::steady_clock::now();
    RefineResult res;
    Pose T = init;
    double gate = p_.icp_max_correspondence_m;
    int it = 0;
    bool converged = false;
    Accumulated last;  // the last full pass at the final gate
    setTarget(tgt);
    for (; it < p_.icp_max_iterations; ++it) {
      // While the gate is still wide the steps are coarse: every third sample estimates them as well.
      const std::size_t stride = gate > p_.icp_min_correspondence_m ? 3 : 1;
      Accumulated acc = accumulate(src.samples, target_, T, p_, static_cast<float>(gate), stride);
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
        last = acc;
        ++it;
        break;
      }
      gate = std::max(p_.icp_min_correspondence_m, gate * 0.6);
    }
    if (converged && !src.icp_points.empty()) T = surfaceCorrection(src.icp_points, T);
    // Converged, the last pass was already the evaluation at the final gate, one step (under the convergence
    // thresholds, 0.1 mm and 1e-4 rad) before T: its inlier and overlap counts are those of T for every
    // purpose they serve, and a separate pass would cost one more iteration per frame.
    RefineResult eval = converged ? statistics(src, T, last) : evaluate(src, target_, T, p_, p_.icp_min_correspondence_m);
    eval.T_target_source = T;
    eval.iterations = it;
    eval.converged = converged;
    eval.hessian = res.hessian;
    eval.message = res.message;
    eval.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return eval;
  }

 private:
  // The voxel samples weigh every surface by its area, which is what holds the slide along the wall (the
  // tubes' oblique flanks), but a sample that straddles a crease sits in mid-air and pulls the pose along the
  // wall's normal. Surface readings have no such bias. So the pose is corrected on the readings, in the three
  // directions their normal equations observe best only (for a wall: the translation along its normal and
  // the two tilts), and the other three stay where the samples put them. Rotations are scaled by the
  // readings' mean depth, so that both kinds of step are compared in metres at the surface.
  Pose surfaceCorrection(const std::vector<Eigen::Vector3f>& pts, Pose T) const {
    double z = 0;  // the source's own depths: the scale does not change with the pose
    for (std::size_t i = 0; i < pts.size(); i += 16) z += pts[i].z();
    const double L = std::max(0.1, z / static_cast<double>((pts.size() + 15) / 16));
    Vector6d d_inv;
    d_inv << 1, 1, 1, 1 / L, 1 / L, 1 / L;
    const auto D_inv = d_inv.asDiagonal();
    for (int k = 0; k < 2; ++k) {
      const Accumulated acc = accumulate(pts, target_, T, p_, static_cast<float>(p_.icp_min_correspondence_m));
      if (acc.inliers < 100) return T;
      const Matrix6d Hs = D_inv * acc.H * D_inv;
      const Vector6d gs = D_inv * acc.g;
      Eigen::SelfAdjointEigenSolver<Matrix6d> es(Hs);
      const Eigen::Matrix<double, 6, 3> U = es.eigenvectors().rightCols<3>();  // eigenvalues ascend
      const Eigen::Matrix3d Hr = U.transpose() * Hs * U;
      const Vector6d y = -U * Hr.ldlt().solve(U.transpose() * gs);
      const Vector6d xi = D_inv * y;
      if (!xi.allFinite()) return T;
      T = applyLeft(xi, T);
      if (xi.head<3>().norm() < 1e-5 && xi.tail<3>().norm() < 1e-5) break;
    }
    return T;
  }

  RegistrationParams p_;
  PackedTarget target_;
};

}  // namespace

RefineResult evaluateAlignment(const ScanView& src, const ScanView& tgt, const Pose& T, const RegistrationParams& p,
                               double gate_m) {
  PackedTarget packed;
  packed.build(tgt);
  return evaluate(src, packed, T, p, gate_m);
}

namespace {
RefineResult evaluate(const ScanView& src, const PackedTarget& tgt, const Pose& T, const RegistrationParams& p,
                      double gate_m) {
  return statistics(src, T, accumulate(src.samples, tgt, T, p, static_cast<float>(gate_m)));
}

RefineResult statistics(const ScanView& src, const Pose& T, const Accumulated& acc) {
  RefineResult r;
  r.T_target_source = T;
  r.inliers = acc.inliers;
  r.rmse_m = acc.inliers ? std::sqrt(acc.sse / acc.inliers) : 0.0;
  r.inlier_fraction = acc.candidates ? static_cast<double>(acc.inliers) / acc.candidates : 0.0;
  const std::size_t seen = src.samples.size() > acc.beyond ? src.samples.size() - acc.beyond : 0;
  r.overlap_fraction = seen ? static_cast<double>(acc.overlapping) / seen : 0.0;
  r.hessian = acc.H;
  return r;
}
}  // namespace

namespace detail {
std::unique_ptr<Refiner> makeProjectiveIcp(const RegistrationParams& p) { return std::make_unique<ProjectiveIcp>(p); }
}  // namespace detail

}  // namespace demoseg
