// The reference refiner: pcl::IterativeClosestPoint (point-to-point, kd-tree association) on the same voxel
// samples. It knows nothing of the sensor model or the odometry; it is kept to measure our refiner against.
#include <chrono>

#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>

#include "builtin.hpp"

namespace demoseg::detail {
namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr toCloud(const std::vector<Eigen::Vector3f>& pts) {
  auto c = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  c->reserve(pts.size());
  for (const auto& p : pts) c->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return c;
}

class PclIcp final : public Refiner {
 public:
  explicit PclIcp(const RegistrationParams& p) : p_(p) {}
  std::string name() const override { return "pcl-icp"; }
  RefineResult refine(const ScanView& src, const ScanView& tgt, const Pose& init, const PosePrior*) override {
    const auto t0 = std::chrono::steady_clock::now();
    if (tgt.id != target_id_) {  // the refined variant keeps one target: build its cloud and tree once
      target_ = toCloud(tgt.samples);
      tree_ = pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
      tree_->setInputCloud(target_);
      target_id_ = tgt.id;
    }
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    icp.setInputSource(toCloud(src.samples));
    icp.setInputTarget(target_);
    icp.setSearchMethodTarget(tree_, true);
    icp.setMaxCorrespondenceDistance(p_.icp_max_correspondence_m);
    icp.setMaximumIterations(std::max(p_.icp_max_iterations, 50));
    icp.setTransformationEpsilon(1e-10);
    icp.setEuclideanFitnessEpsilon(1e-10);
    pcl::PointCloud<pcl::PointXYZ> aligned;
    icp.align(aligned, init.matrix().cast<float>());
    Pose T = Pose::Identity();
    T.matrix() = icp.getFinalTransformation().cast<double>();
    // Re-orthonormalize: PCL accumulates the transform in float.
    T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
    RefineResult r = evaluateAlignment(src, tgt, T, p_, p_.icp_min_correspondence_m);
    r.converged = icp.hasConverged();
    r.iterations = -1;  // PCL does not report it
    r.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }

 private:
  RegistrationParams p_;
  std::uint64_t target_id_ = 0;
  pcl::PointCloud<pcl::PointXYZ>::Ptr target_;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree_;
};

}  // namespace

std::unique_ptr<Refiner> makePclIcp(const RegistrationParams& p) { return std::make_unique<PclIcp>(p); }

}  // namespace demoseg::detail
