// Without cpp-httplib (Debian libcpp-httplib-dev): `demoseg serve` exists and says how to get it.
#include "commands.hpp"

namespace demoseg::tool {

void addServe(CLI::App& app, Runner& run) {
  addUnavailable(app, run, "serve", "Serve a demolish run folder as a live 3D page (needs libcpp-httplib-dev)",
                 "serve: this demoseg was built without cpp-httplib (install libcpp-httplib-dev, e.g. with "
                 "scripts/install-deps.sh, and configure again)");
}

}  // namespace demoseg::tool
