// labctl tune FILE [--jobs N] [--db FILE] [--json]: automatic tuning with NLopt
// (the "tune" section of a study file, docs/studies.md).
#include "command.hpp"

#include "robustlab/lab/output.hpp"
#include "robustlab/studies/tune.hpp"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <thread>
#include <unistd.h>

namespace rl::cli {

namespace {

using nlohmann::json;

std::atomic<bool> gStopTune{false};
extern "C" void onTuneInterrupt(int) {
  gStopTune.store(true);
  std::signal(SIGINT, SIG_DFL);
}

struct TuneArgs {
  std::string file, db = "data/robustlab.db";
  int jobs = 0;
  bool json = false, noProgress = false;
};

std::string num(const json& v) { return v.is_number() ? lab::formatNumber(v.get<double>()) : std::string("—"); }

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::setprecision(digits) << v;
  return s.str();
}

void printResult(const studies::Study& study, const studies::TuneResult& r, const json& res, std::ostream& out) {
  out << "tuned " << study.controller << " on " << study.scenario << " ("
      << (res.value("plants", 1) > 1 ? res.value("aggregate", std::string()) + " case over " + std::to_string(res.value("plants", 1)) + " plants"
                                     : std::string("the preset's plant"))
      << "): " << r.evaluations << " evaluations in " << fixed(r.seconds, 3) << " s; " << r.message << "\n";
  std::string objective;
  for (const auto& o : study.objectives)
    objective += (objective.empty() ? "" : " + ") + (o.weight == 1 ? std::string() : lab::formatNumber(o.weight) + "·") + o.ref.label();
  if (!r.best) {
    out << "no feasible gains found (the preset's gains: objective " << num(res["baseline"]["objective"]) << ")\n";
    return;
  }
  out << std::left << std::setw(12) << "gain" << std::setw(16) << "preset" << "tuned\n";
  for (const auto& [name, v] : r.best->gainJson.items())
    out << std::setw(12) << name << std::setw(16) << num(res["baseline"]["gains"].value(name, json())) << num(v) << "\n";
  out << "objective " << objective << ": preset " << num(res["baseline"]["objective"]) << " -> tuned "
      << num(res["best"]["objective"]);
  if (res.contains("improvement")) out << " (" << fixed(-100 * res["improvement"].get<double>(), 3) << " %)";
  out << "\n";
  bool all = true;
  std::string margins;
  for (const auto& c : res["best"]["conditions"]) {
    all = all && c.value("holds", false);
    margins += (margins.empty() ? "" : ", ") + c.value("id", std::string()) + " " + num(c["margin"]);
  }
  out << "conditions: " << (all ? "all hold" : "NOT all hold") << " (margins: " << margins << ")\n";
  if (!res["baseline"].value("feasible", false)) {
    std::string why;
    for (const auto& v : res["baseline"]["violations"]) why += (why.empty() ? "" : "; ") + v.get<std::string>();
    out << "the preset's gains are not feasible here: " << why << "\n";
  }
}

}  // namespace

void registerTuneCommands(CLI::App& app, Context& ctx, Commands& commands) {
  auto a = std::make_shared<TuneArgs>();
  auto* t = app.add_subcommand("tune", "tune gains with NLopt under the stability conditions (a study file's 'tune')");
  t->add_option("file", a->file, "study file with a 'tune' section")->required();
  t->add_option("--jobs,-j", a->jobs, "plants of a robust tuning in parallel (default: the number of cores)")
      ->check(CLI::Range(1, 1024));
  t->add_option("--db", a->db, "SQLite database (default data/robustlab.db)");
  t->add_flag("--json", a->json, "print the result as JSON");
  t->add_flag("--no-progress", a->noProgress, "no progress line");
  commands.add(t, [&ctx, a] {
    const auto study = studies::loadStudy(a->file, ctx.library());
    (void)studies::parseTune(study, ctx.library());  // bad input before opening the database
    db::Database db(a->db);
    studies::TuneOptions opt;
    const auto hw = std::thread::hardware_concurrency();
    opt.jobs = a->jobs > 0 ? a->jobs : (hw ? static_cast<int>(hw) : 1);
    opt.stop = &gStopTune;
    const bool tty = isatty(STDERR_FILENO) != 0;
    if (!a->noProgress && tty)
      opt.onProgress = [](const studies::TuneProgress& p) {
        std::cerr << "\r" << p.stage << "  " << p.evaluations << "/" << p.budget << " evaluations  best "
                  << (p.best ? lab::formatNumber(*p.best) : std::string("—")) << "\x1b[K" << std::flush;
      };
    std::signal(SIGINT, onTuneInterrupt);
    const auto r = studies::tune(study, ctx.library(), db, opt);
    std::signal(SIGINT, SIG_DFL);
    if (opt.onProgress) std::cerr << "\n";
    json res = r.json();
    res["aggregate"] = study.tune.contains("robust") ? study.tune["robust"].value("aggregate", std::string("worst")) : "nominal";
    if (a->json) std::cout << res.dump(2) << "\n";
    else printResult(study, r, res, std::cout);
    return r.best ? kExitOk : kExitFailure;
  });
}

}  // namespace rl::cli
