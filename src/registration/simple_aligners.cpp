// Odometry-IA (paper Sect. 4.4): the relative odometry between the two frames is the initial guess. On an
// indoor floor with short relocations it is far more reliable than feature matching on a planar wall.
#include <chrono>

#include "builtin.hpp"

namespace demoseg::detail {
namespace {

class OdometryAligner final : public InitialAligner {
 public:
  std::string name() const override { return "odometry"; }
  bool usesOdometry() const override { return true; }
  AlignResult align(const ScanView& source, const ScanView& target) override {
    AlignResult r;
    r.T_target_source = target.odometry.inverse() * source.odometry;
    return r;
  }
};

class IdentityAligner final : public InitialAligner {
 public:
  std::string name() const override { return "identity"; }
  AlignResult align(const ScanView&, const ScanView&) override { return {}; }
};

}  // namespace

std::unique_ptr<InitialAligner> makeOdometryAligner(const RegistrationParams&) { return std::make_unique<OdometryAligner>(); }
std::unique_ptr<InitialAligner> makeIdentityAligner(const RegistrationParams&) { return std::make_unique<IdentityAligner>(); }

}  // namespace demoseg::detail
