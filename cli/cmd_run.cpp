// labctl run SCENARIO [...] | compare SCENARIO [--json]: experiments on the command line.
#include "command.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/lab/run.hpp"

#include <fstream>
#include <iostream>

namespace rl::cli {

namespace {

using nlohmann::json;

ctrl::ParamValues parseSets(const std::vector<std::string>& sets) {
  ctrl::ParamValues out;
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw BadInput("--set '" + s + "': expected NAME=VALUE or NAME=V1,V2,... (one value per joint)");
    const auto values = ctrl::parseList(s.substr(eq + 1));
    if (!values) throw BadInput("--set '" + s + "': '" + s.substr(eq + 1) + "' is not a number or a comma-separated list");
    out[s.substr(0, eq)] = *values;
  }
  return out;
}

// Runs one controller; returns its JSON and whether it diverged.
json runOne(const lab::Scenario& s, const lab::RunOptions& opt, const std::string& csvPath, bool* diverged) {
  lab::Run run(lab::buildExperiment(s, opt));
  run.runToEnd();
  if (!csvPath.empty()) {
    std::ofstream out(csvPath);
    if (!out) throw BadInput("--csv: cannot write '" + csvPath + "'");
    lab::writeCsv(run.recorder(), out);
  }
  *diverged = run.status() == lab::RunStatus::diverged;
  json j = lab::runJson(run, lab::runMetrics(run));
  // Gains that violate a stability condition still run (one learns from seeing it fail), with a warning.
  lab::printConditionWarnings(j, std::cerr);
  return j;
}

struct RunArgs {
  std::string scenario, controller, csvPath;
  std::vector<std::string> sets;
  double duration = 0;
  std::uint64_t seed = 0;
  bool json = false;
  CLI::Option* durationOpt = nullptr;
  CLI::Option* seedOpt = nullptr;
};

}  // namespace

void registerRunCommands(CLI::App& app, Context& ctx, Commands& commands) {
  auto a = std::make_shared<RunArgs>();
  auto* run = app.add_subcommand("run", "run one controller on a scenario and print its metrics");
  run->add_option("scenario", a->scenario, "scenario id")->required();
  run->add_option("--controller", a->controller, "controller id (default: the scenario's first)");
  run->add_option("--set", a->sets, "NAME=VALUE or NAME=V1,V2 (per joint); repeatable");
  a->durationOpt = run->add_option("--duration", a->duration, "duration in s (default: the scenario's)");
  a->seedOpt = run->add_option("--seed", a->seed, "noise seed (default: the scenario's)");
  run->add_option("--csv", a->csvPath, "write the time series to FILE");
  run->add_flag("--json", a->json, "print JSON");
  commands.add(run, [&ctx, a] {
    const auto& s = ctx.library().get(a->scenario);
    lab::RunOptions opt;
    opt.controller = a->controller;
    opt.params = parseSets(a->sets);
    if (a->durationOpt->count()) opt.duration = a->duration;
    if (a->seedOpt->count()) opt.seed = a->seed;
    bool diverged = false;
    json r = runOne(s, opt, a->csvPath, &diverged);
    json doc = {{"scenario", s.id}, {"runs", json::array({r})}};
    if (a->json) std::cout << doc.dump(2) << "\n";
    else lab::printMetricsTable(doc, std::cout);
    return diverged ? kExitDiverged : kExitOk;
  });

  auto c = std::make_shared<RunArgs>();
  auto* cmp = app.add_subcommand("compare", "run every compared controller of a scenario, metrics side by side");
  cmp->add_option("scenario", c->scenario, "scenario id")->required();
  cmp->add_flag("--json", c->json, "print JSON");
  commands.add(cmp, [&ctx, c] {
    const auto& s = ctx.library().get(c->scenario);
    json doc = {{"scenario", s.id}, {"runs", json::array()}};
    bool anyDiverged = false;
    for (const auto& entry : s.controllers) {
      lab::RunOptions opt;
      opt.controller = entry.id;
      bool diverged = false;
      json r = runOne(s, opt, "", &diverged);
      r["label"] = entry.label;
      anyDiverged = anyDiverged || diverged;
      doc["runs"].push_back(r);
    }
    if (c->json) std::cout << doc.dump(2) << "\n";
    else lab::printMetricsTable(doc, std::cout);
    return anyDiverged ? kExitDiverged : kExitOk;
  });
}

}  // namespace rl::cli
