#include "demoseg/sim/scenario.hpp"

#include "demoseg/core/error.hpp"
#include "demoseg/sim/designation.hpp"
#include "demoseg/sim/excavation.hpp"
#include "demoseg/sim/mockup.hpp"

namespace demoseg::sim {

std::vector<std::string> scenarioNames() { return {"mockup", "excavation", "volume-pair", "designation"}; }

namespace {
std::string knownList() {
  std::string s;
  for (const auto& n : scenarioNames()) s += (s.empty() ? "" : ", ") + n;
  return s;
}
}  // namespace

int defaultFrames(const std::string& name) {
  if (name == "mockup") return 30;
  if (name == "excavation") return 12;
  if (name == "volume-pair") return 2;
  if (name == "designation") return 900;  // 30 s at 30 Hz
  throw ParameterError("unknown scenario '" + name + "' (known: " + knownList() + ")");
}

std::unique_ptr<Scenario> makeScenario(const std::string& name, std::uint64_t seed) {
  if (name == "mockup") return std::make_unique<MockupScenario>(seed);
  if (name == "excavation") return std::make_unique<ExcavationScenario>(seed, ExcavationScenario::Mode::Progressive);
  if (name == "volume-pair") return std::make_unique<ExcavationScenario>(seed, ExcavationScenario::Mode::VolumePair);
  if (name == "designation") return std::make_unique<DesignationScenario>(seed);
  throw ParameterError("unknown scenario '" + name + "' (known: " + knownList() + ")");
}

}  // namespace demoseg::sim
