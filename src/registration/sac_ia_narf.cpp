// SAC-IA over NARF (paper Sect. 4.4): NARF keypoints and descriptors taken from the frame's range image
// (a RangeImagePlanar built straight from the organized depth), matched by PCL's
// SampleConsensusInitialAlignment. Features of the last target are cached: the refined variant registers
// every frame against the same first frame.
#include <chrono>
#include <cstdlib>
#include <optional>

#include <pcl/features/narf_descriptor.h>
#include <pcl/features/range_image_border_extractor.h>
#include <pcl/keypoints/narf_keypoint.h>
#include <pcl/point_types.h>
#include <pcl/range_image/range_image_planar.h>
#include <pcl/registration/ia_ransac.h>

#include "builtin.hpp"

namespace demoseg::detail {
namespace {

struct NarfSet {
  pcl::PointCloud<pcl::PointXYZ>::Ptr points{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::PointCloud<pcl::Narf36>::Ptr descriptors{new pcl::PointCloud<pcl::Narf36>};
};

NarfSet computeNarf(const ScanView& v, double support_m) {
  std::vector<float> depth(v.level_points.size());
  for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = ScanView::valid(v.level_points[i]) ? v.level_points[i].z() : 0.0f;
  const float s = static_cast<float>(v.level_scale);
  pcl::RangeImagePlanar image;
  image.setDepthImage(depth.data(), v.level_width, v.level_height, static_cast<float>(v.camera.cx) / s,
                      static_cast<float>(v.camera.cy) / s, static_cast<float>(v.camera.fx) / s,
                      static_cast<float>(v.camera.fy) / s);
  pcl::RangeImageBorderExtractor borders;
  pcl::NarfKeypoint detector(&borders);
  detector.setRangeImage(&image);
  detector.getParameters().support_size = static_cast<float>(support_m);
  pcl::PointCloud<int> keypoint_idx;
  detector.compute(keypoint_idx);
  pcl::Indices indices(keypoint_idx.begin(), keypoint_idx.end());
  NarfSet out;
  if (indices.empty()) return out;
  pcl::NarfDescriptor describer(&image, &indices);
  describer.getParameters().support_size = static_cast<float>(support_m);
  describer.getParameters().rotation_invariant = true;
  pcl::PointCloud<pcl::Narf36> desc;
  describer.compute(desc);
  for (const auto& d : desc) {
    if (!std::isfinite(d.x) || !std::isfinite(d.y) || !std::isfinite(d.z)) continue;
    out.points->push_back(pcl::PointXYZ(d.x, d.y, d.z));
    out.descriptors->push_back(d);
  }
  return out;
}

class SacIaNarfAligner final : public InitialAligner {
 public:
  explicit SacIaNarfAligner(const RegistrationParams& p) : p_(p) {}
  std::string name() const override { return "sac-ia-narf"; }

  AlignResult align(const ScanView& source, const ScanView& target) override {
    const auto t0 = std::chrono::steady_clock::now();
    AlignResult r;
    if (target.id != target_id_) {
      target_storage_ = computeNarf(target, p_.narf_support_m);
      target_ = &target_storage_;
      target_id_ = target.id;
    }
    const NarfSet src = computeNarf(source, p_.narf_support_m);
    if (src.points->size() < 3 || target_->points->size() < 3) {
      r.ok = false;
      r.message = "too few NARF keypoints (source " + std::to_string(src.points->size()) + ", target " +
                  std::to_string(target_->points->size()) + ")";
    } else {
      pcl::SampleConsensusInitialAlignment<pcl::PointXYZ, pcl::PointXYZ, pcl::Narf36> sac;
      sac.setInputSource(src.points);
      sac.setSourceFeatures(src.descriptors);
      sac.setInputTarget(target_->points);
      sac.setTargetFeatures(target_->descriptors);
      sac.setMinSampleDistance(static_cast<float>(p_.sac_min_sample_distance_m));
      sac.setMaxCorrespondenceDistance(p_.sac_max_correspondence_m);
      sac.setMaximumIterations(p_.sac_iterations);
      sac.setNumberOfSamples(3);
      sac.setCorrespondenceRandomness(p_.sac_correspondence_randomness);
      // PCL's SAC-IA draws its samples from std::rand(): seed it for reproducible runs.
      std::srand(static_cast<unsigned>(p_.seed));
      pcl::PointCloud<pcl::PointXYZ> aligned;
      sac.align(aligned);
      Pose T = Pose::Identity();
      T.matrix() = sac.getFinalTransformation().cast<double>();
      T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
      r.T_target_source = T;
      r.ok = sac.hasConverged() && T.matrix().allFinite();
      if (!r.ok) r.message = "SAC-IA did not converge";
    }
    if (!r.ok) r.T_target_source = Pose::Identity();
    r.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }

 private:
  RegistrationParams p_;
  std::uint64_t target_id_ = 0;
  NarfSet* target_ = nullptr;
  NarfSet target_storage_;
};

}  // namespace

std::unique_ptr<InitialAligner> makeSacIaNarfAligner(const RegistrationParams& p) {
  return std::make_unique<SacIaNarfAligner>(p);
}

}  // namespace demoseg::detail
