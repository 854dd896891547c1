// labctl exercises [--json] | exercises show ID [--json] | exercises check ID|--all [--json]:
// the teaching-lab exercises (docs/exercises.md).
#include "command.hpp"

#include "robustlab/exercises/solve.hpp"
#include "robustlab/lab/output.hpp"

#include <cstdio>
#include <iostream>
#include <memory>

namespace rl::cli {

namespace {

using nlohmann::json;

struct ExerciseArgs {
  std::string dir, id;
  bool json = false, all = false, verbose = false;
};

std::unique_ptr<exercises::ExerciseLibrary> load(Context& ctx, const ExerciseArgs& a) {
  return std::make_unique<exercises::ExerciseLibrary>(
      ctx.library(), a.dir.empty() ? exercises::defaultExerciseDir() : std::filesystem::path(a.dir));
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string measuredText(const json& m) {
  if (m.is_number()) return num(m.get<double>());
  if (m.is_string()) return m.get<std::string>();
  if (m.is_null()) return "—";
  return m.dump();
}

std::string solutionText(const exercises::Solution& s) {
  std::string out = s.controller;
  for (const auto& [k, v] : s.params) {
    out += " " + k + "=";
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) out += ',';
      out += num(v[i]);
    }
  }
  return out;
}

void printGrade(const char* label, const exercises::Solution& s, const exercises::Grade& g, double seconds) {
  std::printf("    %-9s %-46s %s  %s/%s  [%.1f s]\n", label, solutionText(s).c_str(),
              g.passed ? (g.pending ? "passes (free text pending)" : "passes") : "fails", num(g.points).c_str(),
              num(g.maxPoints).c_str(), seconds);
  for (const auto& c : g.criteria)
    std::printf("      %s %-44s measured %-12s %s\n", c.passed ? "✓" : "✗", c.name.c_str(), measuredText(c.measured).c_str(),
                c.bound.is_string() ? c.bound.get<std::string>().c_str() : "");
  for (const auto& q : g.questions)
    std::printf("      %s question %-35s answer %s\n", !q.passed ? "…" : *q.passed ? "✓" : "✗", q.id.c_str(),
                q.answer.is_null() ? "—" : q.answer.dump().c_str());
}

int list(Context& ctx, const ExerciseArgs& a) {
  const auto lib = load(ctx, a);
  if (a.json) {
    json out = json::array();
    for (const auto& e : lib->all()) out.push_back(exercises::exerciseSummary(e));
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }
  std::printf("%-22s %-6s %-6s %-22s %s\n", "id", "tasks", "points", "preset", "title");
  for (const auto& e : lib->all())
    std::printf("%-22s %-6zu %-6s %-22s %s\n", e.id.c_str(), e.tasks.size(), num(e.maxPoints()).c_str(), e.scenario.c_str(),
                e.title.c_str());
  return kExitOk;
}

int show(Context& ctx, const ExerciseArgs& a) {
  const auto lib = load(ctx, a);
  const auto& e = lib->get(a.id);
  if (a.json) {
    std::cout << exercises::exerciseJson(e, ctx.library(), true).dump(2) << "\n";
    return kExitOk;
  }
  std::printf("%s — %s\n  course: %s\n  preset: %s; controllers: ", e.id.c_str(), e.title.c_str(), e.course.c_str(),
              e.scenario.c_str());
  for (std::size_t i = 0; i < e.controllers.size(); ++i) std::printf("%s%s", i ? ", " : "", e.controllers[i].c_str());
  std::printf("\n");
  for (const auto& [cid, params] : e.editable) {
    std::printf("  %s: the student sets", cid.c_str());
    for (const auto& [name, r] : params) std::printf(" %s∈[%s, %s]", name.c_str(), num(r.min).c_str(), num(r.max).c_str());
    std::printf("\n");
  }
  for (const auto& t : e.tasks) {
    std::printf("  task %s: %s (%s, %s s%s%s; %s points)\n", t.id.c_str(), t.title.c_str(), t.backend.c_str(),
                num(t.duration).c_str(), t.plantText.empty() ? "" : "; plant ", t.plantText.c_str(), num(t.maxPoints()).c_str());
    for (const auto& c : t.criteria) std::printf("    - %s (%s)\n", c.name.c_str(), num(c.points).c_str());
    for (const auto& q : t.questions) std::printf("    ? %s: %s (%s)\n", q.id.c_str(), q.text.c_str(), num(q.points).c_str());
  }
  return kExitOk;
}

int check(Context& ctx, const ExerciseArgs& a) {
  const auto lib = load(ctx, a);
  std::vector<const exercises::Exercise*> which;
  if (a.all || a.id.empty()) {
    if (!a.all) throw BadInput("exercises check: give an exercise id or --all; allowed ids: " + [&] {
      std::string s;
      for (const auto& id : lib->ids()) s += (s.empty() ? "" : ", ") + id;
      return s;
    }());
    for (const auto& e : lib->all()) which.push_back(&e);
  } else {
    which.push_back(&lib->get(a.id));
  }
  exercises::ReferenceCache cache(ctx.library());
  int tasks = 0, refPass = 0, wrongFail = 0;
  json out = json::array();
  bool ok = true;
  for (const auto* e : which) {
    if (!a.json) std::printf("exercise %s — %s\n", e->id.c_str(), e->title.c_str());
    const auto checks = exercises::checkExercise(*e, ctx.library(), cache);
    json ej = {{"exercise", e->id}, {"tasks", json::array()}};
    for (const auto& c : checks) {
      ++tasks;
      const auto* t = e->findTask(c.task);
      if (c.reference && c.reference->passed) ++refPass;
      if (c.wrong && !c.wrong->passed) ++wrongFail;
      ok = ok && c.ok();
      json tj = {{"task", c.task}, {"ok", c.ok()}, {"problems", c.problems}};
      if (c.reference) tj["reference"] = c.reference->json();
      if (c.wrong) tj["wrong"] = c.wrong->json();
      ej["tasks"].push_back(tj);
      if (a.json) continue;
      std::printf("  task %s — %s\n", c.task.c_str(), t->title.c_str());
      if (c.reference) printGrade("reference", *t->reference, *c.reference, c.referenceSeconds);
      if (c.wrong) printGrade("wrong", *t->wrong, *c.wrong, c.wrongSeconds);
      for (const auto& p : c.problems) std::printf("    PROBLEM: %s\n", p.c_str());
    }
    out.push_back(ej);
  }
  if (a.json) std::cout << out.dump(2) << "\n";
  else
    std::printf("check: %d tasks: %d of %d reference solutions pass, %d of %d wrong answers fail\n", tasks, refPass, tasks,
                wrongFail, tasks);
  return ok ? kExitOk : kExitFailure;
}

}  // namespace

void registerExerciseCommands(CLI::App& app, Context& ctx, Commands& commands) {
  auto args = std::make_shared<ExerciseArgs>();
  auto* ex = app.add_subcommand("exercises", "the teaching-lab exercises: list, show, check their solutions");
  ex->add_option("--dir", args->dir, "folder of exercises (default: the shipped ones, or $ROBUSTLAB_EXERCISES)");
  ex->add_flag("--json", args->json, "JSON output");
  commands.add(ex, [&ctx, args] { return list(ctx, *args); });

  auto* sh = ex->add_subcommand("show", "an exercise's tasks, criteria and questions");
  sh->add_option("id", args->id, "exercise id")->required();
  sh->add_flag("--json", args->json, "JSON output (with the solutions)");
  commands.add(sh, [&ctx, args] { return show(ctx, *args); });

  auto* ck = ex->add_subcommand("check",
                                "run each task's reference solution and typical wrong answer and print their grades; "
                                "exit 1 when a reference fails or a wrong answer passes");
  ck->add_option("id", args->id, "exercise id");
  ck->add_flag("--all", args->all, "every exercise");
  ck->add_flag("--json", args->json, "JSON output");
  commands.add(ck, [&ctx, args] { return check(ctx, *args); });
}

}  // namespace rl::cli
