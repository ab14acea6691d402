#include <map>
#include <mutex>

#include "builtin.hpp"
#include "demoseg/core/error.hpp"

namespace demoseg {
namespace {

template <typename Factory>
struct Registry {
  std::mutex mutex;
  std::map<std::string, Factory> entries;
};

Registry<AlignerFactory>& aligners() {
  static Registry<AlignerFactory> r{{}, {{"odometry", detail::makeOdometryAligner},
                                         {"identity", detail::makeIdentityAligner},
                                         {"sac-ia-narf", detail::makeSacIaNarfAligner}}};
  return r;
}

Registry<RefinerFactory>& refiners() {
  static Registry<RefinerFactory> r{{}, {{"projective-icp", detail::makeProjectiveIcp},
                                         {"pcl-icp", detail::makePclIcp}}};
  return r;
}

template <typename Factory>
std::string known(Registry<Factory>& r) {
  std::string s;
  for (const auto& [name, f] : r.entries) s += (s.empty() ? "" : ", ") + name;
  return s;
}

template <typename Factory>
auto create(Registry<Factory>& r, const std::string& name, const RegistrationParams& p, const char* what) {
  Factory f;
  {
    std::lock_guard<std::mutex> lock(r.mutex);
    const auto it = r.entries.find(name);
    if (it == r.entries.end()) {
      throw ParameterError(std::string("unknown ") + what + " '" + name + "' (known: " + known(r) + ")");
    }
    f = it->second;
  }
  return f(p);  // outside the lock: a factory may build on another registered one
}

template <typename Factory>
std::vector<std::string> names(Registry<Factory>& r) {
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> out;
  for (const auto& [name, f] : r.entries) out.push_back(name);
  return out;
}

}  // namespace

std::unique_ptr<InitialAligner> makeInitialAligner(const std::string& name, const RegistrationParams& params) {
  return create(aligners(), name, params, "initial aligner");
}
std::unique_ptr<Refiner> makeRefiner(const std::string& name, const RegistrationParams& params) {
  return create(refiners(), name, params, "refiner");
}
std::vector<std::string> initialAlignerNames() { return names(aligners()); }
std::vector<std::string> refinerNames() { return names(refiners()); }
void registerInitialAligner(const std::string& name, AlignerFactory factory) {
  std::lock_guard<std::mutex> lock(aligners().mutex);
  aligners().entries[name] = std::move(factory);
}
void registerRefiner(const std::string& name, RefinerFactory factory) {
  std::lock_guard<std::mutex> lock(refiners().mutex);
  refiners().entries[name] = std::move(factory);
}

PosePrior odometryPrior(const Pose& T, const RegistrationParams& p) {
  // Wheel odometry drifts with the distance driven; a floor of a few mm / mrad covers a standing robot's
  // vibration and the camera mount's play.
  const double dist = T.translation().norm();
  const double st = p.odom_translation_sigma_min_m + p.odom_translation_sigma_per_m * dist;
  const double sr = p.odom_rotation_sigma_min_rad + p.odom_rotation_sigma_per_m * dist;
  PosePrior prior;
  prior.mean = T;
  prior.information.setZero();
  prior.information.diagonal() << 1 / (st * st), 1 / (st * st), 1 / (st * st), 1 / (sr * sr), 1 / (sr * sr),
      1 / (sr * sr);
  return prior;
}

}  // namespace demoseg
