// The `demoseg` command-line tool: git-style subcommands over the library. Errors from the library are
// printed as "demoseg <command>: error: <what, where, why>"; the exit status says which kind (exit_codes.hpp,
// docs/tool.md).
#include <iostream>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "demoseg/core/error.hpp"
#include "demoseg/version.hpp"

namespace demoseg::tool {
void addUnavailable(CLI::App& app, Runner& run, const std::string& name, const std::string& description,
                    const std::string& why) {
  auto* cmd = app.add_subcommand(name, description);
  cmd->allow_extras();
  cmd->callback([&run, why] {
    run = [why]() -> int { throw ParameterError(why); };
  });
}
}  // namespace demoseg::tool

int main(int argc, char** argv) {
  CLI::App app{"demoseg " + std::string(demoseg::version_string()) +
               ": perception for autonomous indoor-demolition robots (segmentation plane, obstacles, change "
               "detection)"};
  app.set_version_flag("--version", std::string("demoseg ") + demoseg::version_string());
  app.require_subcommand(1);
  demoseg::tool::Runner run;
  demoseg::tool::addInfo(app, run);
  demoseg::tool::addSegment(app, run);
  demoseg::tool::addBench(app, run);
  demoseg::tool::addSimulate(app, run);
  demoseg::tool::addDiff(app, run);
  demoseg::tool::addProgress(app, run);
  demoseg::tool::addDesignate(app, run);
  demoseg::tool::addDemolish(app, run);
  demoseg::tool::addKinect(app, run);
  demoseg::tool::addRosbag(app, run);
  demoseg::tool::addServe(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return demoseg::tool::exitCodeOf(e);
  }
  const std::string name = app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name();
  try {
    return run ? run() : demoseg::tool::kUsage;
  } catch (const demoseg::Error& e) {
    std::cerr << "demoseg " << name << ": error: " << e.what() << "\n";
    return demoseg::tool::exitCodeOf(e);
  } catch (const std::exception& e) {
    std::cerr << "demoseg " << name << ": internal error: " << e.what() << "\n";
    return demoseg::tool::kInternal;
  }
}
