// labctl scenarios [--json] | controllers [--json]: the presets and the controllers.
#include "command.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/output.hpp"

#include <iomanip>
#include <iostream>

namespace rl::cli {

namespace {

using nlohmann::json;

int listScenarios(const lab::ScenarioLibrary& lib, bool asJson) {
  if (asJson) {
    json out = json::array();
    for (const auto& s : lib.all()) out.push_back(lab::scenarioSummary(s));
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }
  for (const auto& s : lib.all()) {
    std::string ids;
    for (const auto& c : s.controllers) ids += (ids.empty() ? "" : ", ") + c.id;
    std::cout << std::left << std::setw(26) << s.id << s.title << "\n"
              << std::setw(26) << "" << s.thesis << "; controllers: " << ids << "\n";
  }
  return kExitOk;
}

int listControllers(bool asJson) {
  if (asJson) {
    json out = json::array();
    for (const auto& e : ctrl::registry()) out.push_back(lab::controllerJson(e.info));
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }
  for (const auto& e : ctrl::registry()) {
    std::cout << e.info.id << ": " << e.info.name << " " << e.info.equations << "\n  " << e.info.law << "\n";
    for (const auto& p : e.info.params)
      std::cout << "    " << std::left << std::setw(10) << p.name << (p.shape == ctrl::Shape::per_joint ? "[joint] " : "        ")
                << "default " << std::setw(8) << p.defaultValue << " range [" << p.min << ", " << p.max << "] " << p.unit
                << (p.tunable ? "" : " (fixed during a run)") << " — " << p.description << " " << p.equation << "\n";
  }
  return kExitOk;
}

}  // namespace

void registerCatalogueCommands(CLI::App& app, Context& ctx, Commands& commands) {
  auto scenariosJson = std::make_shared<bool>(false);
  auto* scen = app.add_subcommand("scenarios", "list the scenario presets");
  scen->add_flag("--json", *scenariosJson, "print JSON");
  commands.add(scen, [&ctx, scenariosJson] { return listScenarios(ctx.library(), *scenariosJson); });

  auto controllersJson = std::make_shared<bool>(false);
  auto* ctl = app.add_subcommand("controllers", "list the controllers and their parameter schemas");
  ctl->add_flag("--json", *controllersJson, "print the parameter schema as JSON");
  commands.add(ctl, [controllersJson] { return listControllers(*controllersJson); });
}

}  // namespace rl::cli
