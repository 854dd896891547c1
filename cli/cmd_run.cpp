// labctl run SCENARIO [...] | compare SCENARIO [--json]: experiments on the command line.
#include "command.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/numbers.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/lab/run.hpp"

#include <fstream>
#include <iostream>
#include <map>

namespace rl::cli {

namespace {

using nlohmann::json;

// --set NAME=VALUE or NAME=V1,V2,...: the values through the shared number
// parser (decimal only, the full double range); the texts are kept so range
// errors echo the value as typed.
struct Sets {
  ctrl::ParamValues values;
  std::map<std::string, std::vector<std::string>> typed;
};

Sets parseSets(const std::vector<std::string>& sets) {
  Sets out;
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw BadInput("--set '" + s + "': expected NAME=VALUE or NAME=V1,V2,... (one value per joint)");
    const std::string name = s.substr(0, eq), text = s.substr(eq + 1);
    try {
      out.values[name] = lab::numparse::toList(text, "--set " + name + " =");
    } catch (const lab::numparse::NumberError& e) {
      throw BadInput(e.what());
    }
    std::vector<std::string> items;
    std::size_t start = 0;
    for (std::size_t c; (c = text.find(',', start)) != std::string::npos; start = c + 1) items.push_back(text.substr(start, c - start));
    items.push_back(text.substr(start));
    out.typed[name] = std::move(items);
  }
  return out;
}

// Range errors of known parameters, with the value as the user typed it
// (unknown names and sizes are left to the library's validation).
void checkTyped(const Sets& sets, const std::string& controllerId) {
  const auto* entry = ctrl::findController(controllerId);
  if (!entry) return;
  for (const auto& [name, vals] : sets.values) {
    const auto* spec = ctrl::findSpec(entry->info.params, name);
    if (!spec) continue;
    const auto& texts = sets.typed.at(name);
    for (std::size_t i = 0; i < vals.size(); ++i)
      if (auto err = ctrl::checkRange(*spec, vals[i], texts[i])) throw BadInput(*err);
  }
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
  for (const auto& note : run.experiment().notes) std::cerr << "note: " << note << "\n";
  json j = lab::runJson(run, lab::runMetrics(run));
  // Gains that violate a stability condition still run (one learns from seeing it fail), with a warning.
  lab::printConditionWarnings(j, std::cerr);
  return j;
}

struct RunArgs {
  std::string scenario, controller, variant, csvPath;
  std::vector<std::string> sets;
  std::string duration, seed;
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
  run->add_option("--variant", a->variant, "the preset's entry to take the gains from (labctl scenarios --json lists them)");
  run->add_option("--set", a->sets, "NAME=VALUE or NAME=V1,V2 (per joint); repeatable");
  a->durationOpt = run->add_option("--duration", a->duration, "duration in s (default: the scenario's)");
  a->seedOpt = run->add_option("--seed", a->seed, "noise seed (default: the scenario's)");
  run->add_option("--csv", a->csvPath, "write the time series to FILE");
  run->add_flag("--json", a->json, "print JSON");
  commands.add(run, [&ctx, a] {
    const auto& s = ctx.library().get(a->scenario);
    lab::RunOptions opt;
    opt.controller = a->controller;
    opt.variant = a->variant;
    const Sets sets = parseSets(a->sets);
    const auto* entry = a->variant.empty() ? nullptr : s.findVariant(a->variant);
    checkTyped(sets, entry ? entry->id : a->controller.empty() ? s.controllers.front().id : a->controller);
    opt.params = sets.values;
    try {
      if (a->durationOpt->count()) opt.duration = lab::numparse::toDouble(a->duration, "--duration");
      if (a->seedOpt->count()) opt.seed = lab::numparse::toUint(a->seed, "--seed");
    } catch (const lab::numparse::NumberError& e) {
      throw BadInput(e.what());
    }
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
  auto markdown = std::make_shared<bool>(false);
  cmp->add_flag("--markdown", *markdown, "print the metrics as a Markdown table (the tables of docs/reproduction)");
  commands.add(cmp, [&ctx, c, markdown] {
    const auto& s = ctx.library().get(c->scenario);
    json doc = {{"scenario", s.id}, {"runs", json::array()}};
    bool anyDiverged = false;
    for (const auto& entry : s.controllers) {
      lab::RunOptions opt;
      opt.controller = entry.id;
      opt.variant = entry.variant;
      bool diverged = false;
      json r = runOne(s, opt, "", &diverged);
      r["label"] = entry.label;
      anyDiverged = anyDiverged || diverged;
      doc["runs"].push_back(r);
    }
    if (c->json) std::cout << doc.dump(2) << "\n";
    else if (*markdown) lab::printMetricsMarkdown(doc, std::cout);
    else lab::printMetricsTable(doc, std::cout);
    return anyDiverged ? kExitDiverged : kExitOk;
  });
}

}  // namespace rl::cli
