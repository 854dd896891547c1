// Parsing and validating exercises (robustlab/exercises/exercise.hpp).
#include "robustlab/exercises/exercise.hpp"

#include "json_read.hpp"
#include "parse_task.hpp"

#include "robustlab/controllers/registry.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

namespace rl::exercises {

using nlohmann::json;
using namespace detail;

const char* toString(Criterion::Kind k) {
  switch (k) {
    case Criterion::Kind::metric: return "metric";
    case Criterion::Kind::status: return "status";
    case Criterion::Kind::condition: return "condition";
    case Criterion::Kind::param: return "param";
    case Criterion::Kind::signal: return "signal";
  }
  return "?";
}

const char* toString(Question::Kind k) {
  switch (k) {
    case Question::Kind::number: return "number";
    case Question::Kind::choice: return "choice";
    case Question::Kind::text: return "text";
  }
  return "?";
}

double Task::maxPoints() const {
  double p = 0;
  for (const auto& c : criteria) p += c.points;
  for (const auto& q : questions) p += q.points;
  return p;
}

bool Task::needsSeries() const {
  for (const auto& c : criteria)
    if (c.kind == Criterion::Kind::signal) return true;
  for (const auto& q : questions)
    if (q.fromRun && q.fromRun->kind == Criterion::Kind::signal) return true;
  return false;
}

const Task* Exercise::findTask(const std::string& taskId) const {
  for (const auto& t : tasks)
    if (t.id == taskId) return &t;
  return nullptr;
}

std::vector<std::string> Exercise::taskIds() const {
  std::vector<std::string> out;
  for (const auto& t : tasks) out.push_back(t.id);
  return out;
}

double Exercise::maxPoints() const {
  double p = 0;
  for (const auto& t : tasks) p += t.maxPoints();
  return p;
}

namespace {

const std::regex kIdPattern("^[a-z0-9][a-z0-9_-]{0,63}$");

std::string checkedId(const json& v, const std::string& where) {
  const std::string id = text(v, where);
  if (!std::regex_match(id, kIdPattern))
    throw ExerciseError(where + ": '" + id + "' is not a valid id; allowed: 1–64 of a–z 0–9 _ -, starting with a letter or digit");
  return id;
}

// "2026-12-20T23:59:00Z", "2026-12-20T23:59Z" or "2026-12-20" (end of that day, UTC) → "2026-12-20T23:59:00.000Z".
std::string parseDeadline(const json& v, const std::string& where) {
  const std::string s = text(v, where);
  static const std::regex full(R"(^(\d{4})-(\d{2})-(\d{2})T(\d{2}):(\d{2})(:(\d{2}))?Z$)");
  static const std::regex day(R"(^(\d{4})-(\d{2})-(\d{2})$)");
  std::smatch m;
  int Y = 0, M = 0, D = 0, h = 23, mi = 59, sec = 59;
  if (std::regex_match(s, m, full)) {
    Y = std::stoi(m[1]);
    M = std::stoi(m[2]);
    D = std::stoi(m[3]);
    h = std::stoi(m[4]);
    mi = std::stoi(m[5]);
    sec = m[7].matched ? std::stoi(m[7]) : 0;
  } else if (std::regex_match(s, m, day)) {
    Y = std::stoi(m[1]);
    M = std::stoi(m[2]);
    D = std::stoi(m[3]);
  } else {
    throw ExerciseError(where + ": '" + s + "' is not a date; allowed: \"YYYY-MM-DD\" (the end of that day, UTC) or "
                        "\"YYYY-MM-DDTHH:MM[:SS]Z\" (UTC)");
  }
  if (M < 1 || M > 12 || D < 1 || D > 31 || h > 23 || mi > 59 || sec > 59)
    throw ExerciseError(where + ": '" + s + "' is not a valid date and time");
  const int ms = s.size() == 10 ? 999 : 0;  // a day ends at 23:59:59.999
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", Y, M, D, h, mi, sec, ms);
  return buf;
}

std::uint64_t fnv1a(const std::string& s, std::uint64_t h = 1469598103934665603ULL) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

// Parameters the student may set: {controller: {param: {"min": a, "max": b}}}.
void parseEditable(Exercise& ex, const json& j, const lab::Scenario& s, const std::string& where) {
  if (!j.is_object()) throw ExerciseError(where + ": expected {controller: {parameter: {\"min\": a, \"max\": b}}}");
  for (const auto& [cid, params] : j.items()) {
    const std::string w = where + "." + cid;
    if (std::find(ex.controllers.begin(), ex.controllers.end(), cid) == ex.controllers.end())
      throw ExerciseError(w + ": '" + cid + "' is not one of the exercise's controllers; allowed: " + join(ex.controllers),
                          ex.controllers);
    const auto& specs = ctrl::findController(cid)->info.params;
    std::vector<std::string> names;
    for (const auto& p : specs) names.push_back(p.name);
    if (!params.is_object()) throw ExerciseError(w + ": expected {parameter: {\"min\": a, \"max\": b}}");
    for (const auto& [name, range] : params.items()) {
      const std::string wp = w + "." + name;
      const auto* spec = ctrl::findSpec(specs, name);
      if (!spec) throw ExerciseError(wp + ": '" + name + "' is not a parameter of " + cid + "; allowed: " + join(names), names);
      ParamRange r{spec->min, spec->max};
      if (range.is_boolean() && range.get<bool>()) {
        // the controller's whole declared range
      } else {
        onlyKeys(range, wp, {"min", "max"});
        if (range.contains("min")) r.min = number(range.at("min"), wp + ".min");
        if (range.contains("max")) r.max = number(range.at("max"), wp + ".max");
        for (double x : {r.min, r.max})
          if (auto err = ctrl::checkRange(*spec, x)) throw ExerciseError(wp + ": " + *err);
        if (!(r.min <= r.max)) throw ExerciseError(wp + ": min (" + num(r.min) + ") must not exceed max (" + num(r.max) + ")");
      }
      ex.editable[cid][name] = r;
    }
  }
  (void)s;
}

void parseLocked(Exercise& ex, const json& j, const lab::Scenario& s, const std::string& where) {
  if (!j.is_object()) throw ExerciseError(where + ": expected {controller: {parameter: value}}");
  for (const auto& [cid, params] : j.items()) {
    const std::string w = where + "." + cid;
    if (std::find(ex.controllers.begin(), ex.controllers.end(), cid) == ex.controllers.end())
      throw ExerciseError(w + ": '" + cid + "' is not one of the exercise's controllers; allowed: " + join(ex.controllers),
                          ex.controllers);
    const auto values = solutionParams(params, w);
    const auto& specs = ctrl::findController(cid)->info.params;
    if (auto err = ctrl::validate(specs, s.dof, values)) throw ExerciseError(w + ": " + err->message, err->allowed);
    for (const auto& [name, v] : values)
      if (ex.editable[cid].count(name))
        throw ExerciseError(w + "." + name + ": '" + name + "' is both locked and set by the student; choose one");
    ex.locked[cid] = values;
  }
}

}  // namespace

ctrl::ParamValues solutionParams(const json& j, const std::string& where) {
  ctrl::ParamValues out;
  if (!j.is_object()) throw ExerciseError(where + ": expected {parameter: number or [one per joint]}");
  for (const auto& [k, v] : j.items()) {
    std::vector<double> vals;
    if (v.is_number()) vals.push_back(number(v, where + "." + k));
    else if (v.is_array() && !v.empty())
      for (std::size_t i = 0; i < v.size(); ++i) vals.push_back(number(v[i], at(where + "." + k, i)));
    else
      throw ExerciseError(where + "." + k + ": expected a number or a list of numbers (one per joint)");
    out[k] = vals;
  }
  return out;
}

Exercise parseExercise(const json& j, const lab::ScenarioLibrary& lib, const std::string& where) {
  onlyKeys(j, where, {"id", "title", "course", "order", "summary", "goals", "instructions", "instructions_file", "scenario",
                      "controllers", "parameters", "locked", "deadline", "submissions", "duration", "tasks"});
  Exercise ex;
  ex.raw = j;
  ex.id = checkedId(required(j, "id", where), where + ".id");
  ex.title = text(required(j, "title", where), where + ".title");
  ex.course = textOr(j, "course", where);
  ex.summary = textOr(j, "summary", where);
  ex.instructions = textOr(j, "instructions", where);
  if (j.contains("order")) ex.order = static_cast<int>(number(j.at("order"), where + ".order"));
  if (j.contains("goals")) ex.goals = texts(j.at("goals"), where + ".goals");
  ex.scenario = text(required(j, "scenario", where), where + ".scenario");
  const auto* s = lib.find(ex.scenario);
  if (!s) throw ExerciseError(where + ".scenario: unknown preset '" + ex.scenario + "'; allowed: " + join(lib.ids()), lib.ids());
  ex.controllers = texts(required(j, "controllers", where), where + ".controllers");
  if (ex.controllers.empty()) throw ExerciseError(where + ".controllers: name at least one controller");
  for (std::size_t i = 0; i < ex.controllers.size(); ++i)
    if (!ctrl::findController(ex.controllers[i]))
      throw ExerciseError(at(where + ".controllers", i) + ": unknown controller '" + ex.controllers[i] +
                              "'; allowed: " + join(ctrl::controllerIds()),
                          ctrl::controllerIds());
  if (j.contains("parameters")) parseEditable(ex, j.at("parameters"), *s, where + ".parameters");
  if (j.contains("locked")) parseLocked(ex, j.at("locked"), *s, where + ".locked");
  if (j.contains("deadline")) ex.deadline = parseDeadline(j.at("deadline"), where + ".deadline");
  if (j.contains("submissions")) {
    const double n = number(j.at("submissions"), where + ".submissions");
    if (n < 0 || n > 1000 || n != static_cast<int>(n))
      throw ExerciseError(where + ".submissions: " + num(n) + " is not allowed; allowed: a whole number from 0 (unlimited) to 1000");
    ex.submissions = static_cast<int>(n);
  }
  double duration = s->duration;
  if (j.contains("duration")) duration = number(j.at("duration"), where + ".duration");
  const json& tasks = required(j, "tasks", where);
  if (!tasks.is_array() || tasks.empty()) throw ExerciseError(where + ".tasks: expected a non-empty list of tasks");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    ex.tasks.push_back(parseTask(ex, tasks[i], *s, lib, duration, at(where + ".tasks", i)));
    if (!ids.insert(ex.tasks.back().id).second)
      throw ExerciseError(at(where + ".tasks", i) + ".id: task '" + ex.tasks.back().id + "' appears twice");
  }
  // Relative bounds name tasks that exist and have a reference solution.
  for (std::size_t i = 0; i < ex.tasks.size(); ++i)
    for (std::size_t k = 0; k < ex.tasks[i].criteria.size(); ++k)
      for (const auto* b : {&ex.tasks[i].criteria[k].min, &ex.tasks[i].criteria[k].max}) {
        if (!*b || !(*b)->relative) continue;
        const std::string w = at(at(where + ".tasks", i) + ".criteria", k);
        const std::string& tid = (*b)->task.empty() ? ex.tasks[i].id : (*b)->task;
        const Task* t = ex.findTask(tid);
        if (!t) throw ExerciseError(w + ": the bound refers to task '" + tid + "', which is not in the exercise; allowed: " +
                                    join(ex.taskIds()), ex.taskIds());
        if (!t->reference) throw ExerciseError(w + ": the bound is relative to the reference of task '" + tid + "', which has none");
      }

  // What determines the grades: the preset, and everything but the texts shown around it.
  json key = j;
  for (const char* k : {"title", "summary", "goals", "instructions", "instructions_file", "course", "order"}) key.erase(k);
  key["preset"] = s->raw;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a(key.dump())));
  ex.hash = buf;
  return ex;
}

Exercise loadExercise(const std::filesystem::path& dir, const lab::ScenarioLibrary& lib) {
  const auto file = dir / "exercise.json";
  const std::string where = file.string();
  std::ifstream in(file);
  if (!in) throw ExerciseError(where + ": cannot be read");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw ExerciseError(where + ": invalid JSON: " + e.what());
  }
  if (!j.is_object()) throw ExerciseError(where + ": expected an object");
  const std::string folder = dir.filename().string();
  if (j.contains("id") && j.at("id").is_string() && j.at("id").get<std::string>() != folder)
    throw ExerciseError(where + ".id: '" + j.at("id").get<std::string>() + "' differs from the folder name '" + folder +
                        "'; the id is the folder's name");
  if (!j.contains("id")) j["id"] = folder;
  // The instructions: inline, from instructions_file, or from instructions.md beside it.
  std::filesystem::path md;
  if (j.contains("instructions_file")) {
    const std::string f = text(j.at("instructions_file"), where + ".instructions_file");
    if (f.find("..") != std::string::npos || f.empty() || f[0] == '/')
      throw ExerciseError(where + ".instructions_file: '" + f + "' must be a file in the exercise's folder");
    md = dir / f;
    if (j.contains("instructions"))
      throw ExerciseError(where + ": give either 'instructions' (Markdown) or 'instructions_file', not both");
    if (!std::filesystem::exists(md)) throw ExerciseError(where + ".instructions_file: '" + md.string() + "' does not exist");
  } else if (!j.contains("instructions") && std::filesystem::exists(dir / "instructions.md")) {
    md = dir / "instructions.md";
  }
  if (!md.empty()) {
    std::ifstream mi(md);
    std::ostringstream os;
    os << mi.rdbuf();
    j["instructions"] = os.str();
    j.erase("instructions_file");
  }
  Exercise ex = parseExercise(j, lib, where);
  ex.file = file;
  return ex;
}

std::filesystem::path defaultExerciseDir() {
  if (const char* env = std::getenv("ROBUSTLAB_EXERCISES"); env && *env) return env;
  return ROBUSTLAB_EXERCISE_DIR;
}

ExerciseLibrary::ExerciseLibrary(const lab::ScenarioLibrary& lib, const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw ExerciseError("exercise directory '" + dir.string() + "' does not exist (set ROBUSTLAB_EXERCISES)");
  std::vector<std::filesystem::path> dirs;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.is_directory() && std::filesystem::exists(entry.path() / "exercise.json")) dirs.push_back(entry.path());
  std::sort(dirs.begin(), dirs.end());
  for (const auto& d : dirs) exercises_.push_back(loadExercise(d, lib));
  std::stable_sort(exercises_.begin(), exercises_.end(),
                   [](const Exercise& a, const Exercise& b) { return a.order != b.order ? a.order < b.order : a.id < b.id; });
}

const Exercise* ExerciseLibrary::find(const std::string& id) const {
  for (const auto& e : exercises_)
    if (e.id == id) return &e;
  return nullptr;
}

const Exercise& ExerciseLibrary::get(const std::string& id) const {
  if (const auto* e = find(id)) return *e;
  throw ExerciseError("unknown exercise '" + id + "'; allowed: " + join(ids()), ids());
}

std::vector<std::string> ExerciseLibrary::ids() const {
  std::vector<std::string> out;
  for (const auto& e : exercises_) out.push_back(e.id);
  return out;
}

}  // namespace rl::exercises
