// labctl: the RobustLab command line. Each command group registers itself
// from its own file (cli/cmd_<group>.cpp, declared in cli/command.hpp):
//
//   labctl scenarios [--json]
//   labctl controllers [--json]
//   labctl run SCENARIO [--controller ID] [--set NAME=VALUE]... [--duration S] [--seed N] [--csv FILE] [--json]
//   labctl compare SCENARIO [--json]
//   labctl hw scan|emulate|calibrate ...   (the hardware layer; see hardware/commands.hpp)
//   labctl study run FILE [--jobs N] [--db FILE] [--shard i/N] | export | list | submit | status | gather
//   labctl tune FILE [--jobs N] [--db FILE] [--json]
//   labctl exercises [--json] | exercises show ID | exercises check ID|--all [--json]
//
// Exit codes: 0 success, 2 bad input (unknown names, out-of-range values),
// 3 a run diverged, 1 anything else.
#include "command.hpp"

#include <iostream>

int main(int argc, char** argv) {
  using namespace rl::cli;
  CLI::App app{"labctl — run robust-control experiments of the RobustLab thesis presets"};
  app.require_subcommand(1);
  Context ctx;
  app.add_option("--scenarios", ctx.scenarioDir, "directory of scenario presets (default: the shipped ones)");

  Commands commands;
  registerCatalogueCommands(app, ctx, commands);
  registerRunCommands(app, ctx, commands);
  registerHardwareCommands(app, ctx, commands);
  registerStudyCommands(app, ctx, commands);
  registerTuneCommands(app, ctx, commands);
  registerExerciseCommands(app, ctx, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }

  try {
    const auto* action = commands.chosen();
    if (!action) return kExitBadInput;  // require_subcommand makes this unreachable
    return (*action)();
  } catch (const rl::lab::ScenarioError& e) {
    std::cerr << "labctl: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const BadInput& e) {
    std::cerr << "labctl: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "labctl: " << e.what() << "\n";
    return kExitFailure;
  }
}
