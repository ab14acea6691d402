// Without cpp-httplib (Debian libcpp-httplib-dev): `demoseg serve` exists and says how to get it.
#include "commands.hpp"
#include "demoseg/core/error.hpp"

namespace demoseg::tool {

void addServe(CLI::App& app, Runner& run) {
  auto* cmd = app.add_subcommand("serve", "Serve a demolish run folder as a live 3D page (needs libcpp-httplib-dev)");
  cmd->allow_extras();
  cmd->callback([&run] {
    run = [] {
      throw ParameterError("serve: this demoseg was built without cpp-httplib (install libcpp-httplib-dev, e.g. with "
                           "scripts/install-deps.sh, and configure again)");
      return 0;
    };
  });
}

}  // namespace demoseg::tool
