// The command groups of labctl. Each group lives in its own cli/cmd_<group>.cpp
// and registers its subcommands with an action; labctl.cpp calls the
// registration functions and runs the action of the subcommand given.
//
// Exit codes (every command): 0 success, 2 bad input (the message names what
// was wrong and what is allowed), 3 a run diverged, 1 anything else.
#pragma once

#include "robustlab/lab/scenario.hpp"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace rl::cli {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;
constexpr int kExitDiverged = 3;

// Bad input found by a command (exit 2); the message is printed after "labctl: ".
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What every command may use: the global options and lazily loaded presets.
class Context {
 public:
  std::string scenarioDir;  // --scenarios (empty: the shipped presets)

  const lab::ScenarioLibrary& library() {
    if (!library_)
      library_ = std::make_unique<lab::ScenarioLibrary>(
          scenarioDir.empty() ? lab::defaultScenarioDir() : std::filesystem::path(scenarioDir));
    return *library_;
  }

 private:
  std::unique_ptr<lab::ScenarioLibrary> library_;
};

// The subcommands registered so far, each with what it does when chosen.
class Commands {
 public:
  using Action = std::function<int()>;
  void add(CLI::App* subcommand, Action action) { actions_.emplace_back(subcommand, std::move(action)); }
  // The action of the subcommand that was parsed (nested subcommands: the deepest).
  const Action* chosen() const {
    const Action* found = nullptr;
    for (const auto& [sub, action] : actions_)
      if (sub->parsed()) found = &action;
    return found;
  }

 private:
  std::vector<std::pair<CLI::App*, Action>> actions_;
};

// One line each per command group (cli/cmd_<group>.cpp).
void registerCatalogueCommands(CLI::App& app, Context& ctx, Commands& commands);  // scenarios, controllers
void registerRunCommands(CLI::App& app, Context& ctx, Commands& commands);        // run, compare
void registerHardwareCommands(CLI::App& app, Context& ctx, Commands& commands);   // hw ...
void registerStudyCommands(CLI::App& app, Context& ctx, Commands& commands);      // study run|export|list|submit|status|gather
void registerTuneCommands(CLI::App& app, Context& ctx, Commands& commands);       // tune
void registerExerciseCommands(CLI::App& app, Context& ctx, Commands& commands);   // exercises [show|check]

}  // namespace rl::cli
