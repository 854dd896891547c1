#include "parse_task.hpp"

#include "json_read.hpp"

#include "robustlab/lab/numbers.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/exercises/grading.hpp"
#include "robustlab/exercises/solve.hpp"
#include "robustlab/lab/run.hpp"

#include <algorithm>
#include <regex>
#include <set>

namespace rl::exercises {

using nlohmann::json;
using namespace detail;

namespace {

const std::vector<std::string> kStatuses = {"completed", "stopped", "diverged", "failed"};
const std::vector<std::string> kCommon = {"name", "points", "pass", "fail"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// What the task's controllers offer, for checking criteria that name a condition, a gain or a signal.
struct Offer {
  std::set<std::string> conditions;  // ids and equations
  std::set<std::string> params;
  std::set<std::string> channels;
  std::vector<std::string> conditionList, paramList, channelList;
};

Offer offerOf(const Task& t, const lab::Scenario& s) {
  Offer o;
  for (const auto& cid : t.controllers) {
    lab::RunOptions opt;
    opt.controller = cid;
    opt.duration = t.duration;
    auto e = lab::buildExperiment(s, opt);
    for (const auto& c : e.controller->conditions()) {
      if (o.conditions.insert(c.id).second) o.conditionList.push_back(c.equation + " " + c.id);
      o.conditions.insert(c.equation);
    }
    for (const auto& p : e.controller->info().params)
      if (o.params.insert(p.name).second) o.paramList.push_back(p.name);
    for (const auto& ch : lab::channelLayout(e))
      if (ch.name != "t" && o.channels.insert(ch.name).second) o.channelList.push_back(ch.name);
  }
  return o;
}

Bound parseBound(const json& v, const std::string& where) {
  Bound b;
  if (v.is_number()) {
    b.value = number(v, where);
    return b;
  }
  if (!v.is_object())
    throw ExerciseError(where + ": expected a number or {\"times\": f[, \"task\": id]} (f × the same measure on the "
                        "reference solution)");
  onlyKeys(v, where, {"times", "task"});
  b.relative = true;
  b.value = number(required(v, "times", where), where + ".times");
  if (!(b.value > 0)) throw ExerciseError(where + ".times: expected a factor > 0");
  b.task = textOr(v, "task", where);
  return b;
}

void parseBounds(Criterion& c, const json& j, const std::string& where, bool allowRelative) {
  if (j.contains("min")) c.min = parseBound(j.at("min"), where + ".min");
  if (j.contains("max")) c.max = parseBound(j.at("max"), where + ".max");
  if (!c.min && !c.max) throw ExerciseError(where + ": give 'min', 'max' or both");
  for (const auto* b : {&c.min, &c.max})
    if (*b && (*b)->relative && !allowRelative)
      throw ExerciseError(where + ": only metric criteria take a bound relative to the reference");
  if (c.min && c.max && !c.min->relative && !c.max->relative && c.min->value > c.max->value)
    throw ExerciseError(where + ": min (" + num(c.min->value) + ") is above max (" + num(c.max->value) + ")");
}

int jointOf(const json& v, int dof, const std::string& where) {
  const double x = number(v, where);
  if (x != static_cast<int>(x) || x < 1 || x > dof)
    throw ExerciseError(where + ": " + num(x) + " is not a joint; allowed: 1 to " + std::to_string(dof) + " or \"all\"");
  return static_cast<int>(x) - 1;
}

void parseWindow(Criterion& c, const json& j, double duration, const std::string& where) {
  const std::vector<std::string> reduces = {"final", "max", "min", "mean", "max_abs", "at"};
  if (j.contains("at")) {
    c.reduce = Criterion::Reduce::at;
    c.at = number(j.at("at"), where + ".at");
    if (*c.at < 0 || *c.at > duration)
      throw ExerciseError(where + ".at: " + num(*c.at) + " s is outside the run; allowed: 0 to " + num(duration) + " s");
    if (j.contains("reduce") || j.contains("from") || j.contains("to"))
      throw ExerciseError(where + ": 'at' stands alone (the value at that time); drop 'reduce', 'from' and 'to'");
    return;
  }
  const std::string r = j.contains("reduce") ? oneOf(j.at("reduce"), where + ".reduce", {"final", "max", "min", "mean", "max_abs"}) : "final";
  c.reduce = r == "final" ? Criterion::Reduce::final
             : r == "max" ? Criterion::Reduce::max
             : r == "min" ? Criterion::Reduce::min
             : r == "mean" ? Criterion::Reduce::mean
                           : Criterion::Reduce::max_abs;
  if (j.contains("from")) c.from = number(j.at("from"), where + ".from");
  if (j.contains("to")) c.to = number(j.at("to"), where + ".to");
  if (c.from && c.to && !(*c.from < *c.to)) throw ExerciseError(where + ": 'from' must be before 'to'");
  for (const auto& t : {c.from, c.to})
    if (t && (*t < 0 || *t > duration))
      throw ExerciseError(where + ": " + num(*t) + " s is outside the run; allowed: 0 to " + num(duration) + " s");
  (void)reduces;
}

void parseSignal(Criterion& c, const json& j, const Offer& o, double duration, const std::string& where) {
  c.kind = Criterion::Kind::signal;
  c.signal = text(j.at("signal"), where + ".signal");
  if (!o.channels.count(c.signal))
    throw ExerciseError(where + ".signal: the task's controllers record no signal '" + c.signal + "'; allowed: " +
                            join(o.channelList),
                        o.channelList);
  parseWindow(c, j, duration, where);
}

Criterion parseCriterion(const json& j, const Task& t, const lab::Scenario& s, const Offer& o, const std::string& where) {
  if (!j.is_object()) throw ExerciseError(where + ": expected an object");
  const std::vector<std::string> kinds = {"metric", "status", "condition", "param", "signal"};
  std::vector<std::string> given;
  for (const auto& k : kinds)
    if (j.contains(k)) given.push_back(k);
  if (given.size() != 1)
    throw ExerciseError(where + ": a criterion names exactly one of " + join(kinds) +
                            (given.empty() ? std::string(" (none given)") : "; got " + join(given)),
                        kinds);
  Criterion c;
  const std::string kind = given[0];
  if (kind == "metric") {
    onlyKeys(j, where, with({"metric", "joint", "abs", "min", "max"}, kCommon));
    c.kind = Criterion::Kind::metric;
    if (j.contains("abs")) {
      if (!j.at("abs").is_boolean()) throw ExerciseError(where + ".abs: expected true or false");
      c.absolute = j.at("abs").get<bool>();
    }
    json ref = {{"metric", j.at("metric")}};
    const json jn = j.value("joint", json("all"));
    if (jn.is_string() && jn.get<std::string>() == "all") c.everyJoint = true;
    else ref["joint"] = jn;
    try {
      c.metric = studies::parseMetricRef(ref, s.dof, where);
    } catch (const lab::ScenarioError& e) {
      throw ExerciseError(std::string(e.what()) + (jn.is_string() ? " (or \"all\": every joint)" : ""), e.allowed());
    }
    parseBounds(c, j, where, true);
  } else if (kind == "status") {
    onlyKeys(j, where, with({"status"}, kCommon));
    c.kind = Criterion::Kind::status;
    const json& v = j.at("status");
    if (v.is_array()) {
      for (std::size_t i = 0; i < v.size(); ++i) c.statuses.push_back(oneOf(v[i], at(where + ".status", i), kStatuses));
      if (c.statuses.empty()) throw ExerciseError(where + ".status: expected at least one status");
    } else {
      c.statuses.push_back(oneOf(v, where + ".status", kStatuses));
    }
  } else if (kind == "condition") {
    onlyKeys(j, where, with({"condition", "holds"}, kCommon));
    c.kind = Criterion::Kind::condition;
    c.condition = text(j.at("condition"), where + ".condition");
    if (c.condition != "all" && !o.conditions.count(c.condition))
      throw ExerciseError(where + ".condition: the task's controllers (" + join(t.controllers) + ") have no condition '" +
                              c.condition + "'; allowed: \"all\" or an equation or id of " + join(o.conditionList),
                          o.conditionList);
    if (j.contains("holds")) {
      if (!j.at("holds").is_boolean()) throw ExerciseError(where + ".holds: expected true or false");
      c.holds = j.at("holds").get<bool>();
    }
  } else if (kind == "param") {
    onlyKeys(j, where, with({"param", "joint", "min", "max"}, kCommon));
    c.kind = Criterion::Kind::param;
    c.param = text(j.at("param"), where + ".param");
    if (!o.params.count(c.param))
      throw ExerciseError(where + ".param: the task's controllers have no parameter '" + c.param + "'; allowed: " +
                              join(o.paramList),
                          o.paramList);
    if (j.contains("joint") && !(j.at("joint").is_string() && j.at("joint").get<std::string>() == "all"))
      c.joint = jointOf(j.at("joint"), s.dof, where + ".joint");
    parseBounds(c, j, where, false);
  } else {
    onlyKeys(j, where, with({"signal", "reduce", "at", "from", "to", "min", "max"}, kCommon));
    parseSignal(c, j, o, t.duration, where);
    parseBounds(c, j, where, false);
  }
  if (j.contains("points")) {
    c.points = number(j.at("points"), where + ".points");
    if (c.points < 0) throw ExerciseError(where + ".points: expected a number ≥ 0");
  }
  c.passFeedback = textOr(j, "pass", where);
  c.failFeedback = textOr(j, "fail", where);
  c.name = j.contains("name") ? text(j.at("name"), where + ".name") : criterionName(c);
  return c;
}

Question parseQuestion(const json& j, const Offer& o, double duration, int dof, const std::string& where) {
  onlyKeys(j, where, {"id", "text", "kind", "points", "pass", "fail", "answer", "tolerance", "unit", "choices"});
  Question q;
  q.id = text(required(j, "id", where), where + ".id");
  if (!std::regex_match(q.id, std::regex("^[A-Za-z0-9_-]{1,32}$")))
    throw ExerciseError(where + ".id: '" + q.id + "' is not a valid id; allowed: 1–32 of A–Z a–z 0–9 _ -");
  q.text = text(required(j, "text", where), where + ".text");
  std::string kind;
  if (j.contains("kind")) kind = oneOf(j.at("kind"), where + ".kind", {"number", "choice", "text"});
  else kind = j.contains("choices") ? "choice" : j.contains("answer") && !j.at("answer").is_string() ? "number" : "text";
  q.kind = kind == "number" ? Question::Kind::number : kind == "choice" ? Question::Kind::choice : Question::Kind::text;
  if (j.contains("points")) {
    q.points = number(j.at("points"), where + ".points");
    if (q.points < 0) throw ExerciseError(where + ".points: expected a number ≥ 0");
  }
  q.passFeedback = textOr(j, "pass", where);
  q.failFeedback = textOr(j, "fail", where);
  q.unit = textOr(j, "unit", where);
  if (q.kind == Question::Kind::number) {
    const json& a = required(j, "answer", where);
    if (a.is_object() && a.contains("metric")) {
      onlyKeys(a, where + ".answer", {"metric", "joint", "abs"});
      Criterion c;
      c.kind = Criterion::Kind::metric;
      json ref = {{"metric", a.at("metric")}};
      if (a.contains("joint")) ref["joint"] = a.at("joint");
      c.metric = studies::parseMetricRef(ref, dof, where + ".answer");
      if (a.contains("abs")) c.absolute = a.at("abs").is_boolean() && a.at("abs").get<bool>();
      c.name = criterionName(c);
      q.fromRun = c;
    } else if (a.is_object()) {
      onlyKeys(a, where + ".answer", {"signal", "reduce", "at", "from", "to", "metric", "joint"});
      Criterion c;
      parseSignal(c, a, o, duration, where + ".answer");
      c.name = criterionName(c);
      q.fromRun = c;
    } else {
      q.answer = number(a, where + ".answer");
    }
    q.tolerance = 0.01;
    q.tolRelative = true;
    if (j.contains("tolerance")) {
      const json& t = j.at("tolerance");
      if (t.is_string()) {
        const std::string ts = t.get<std::string>();
        std::smatch m;
        static const std::regex pct(R"(^\s*([0-9]+(\.[0-9]+)?)\s*%\s*$)");
        if (!std::regex_match(ts, m, pct))
          throw ExerciseError(where + ".tolerance: '" + ts + "' is not allowed; allowed: a number (absolute) or \"N%\" (relative)");
        const auto pc = lab::numparse::parseDouble(m[1].str());
        if (!pc) throw ExerciseError(where + ".tolerance: " + lab::numparse::describe(pc.error, "the percentage", m[1].str()));
        q.tolerance = pc.value / 100;
        q.tolRelative = true;
      } else {
        q.tolerance = number(t, where + ".tolerance");
        q.tolRelative = false;
      }
      if (q.tolerance < 0) throw ExerciseError(where + ".tolerance: expected a tolerance ≥ 0");
    }
  } else if (q.kind == Question::Kind::choice) {
    q.choices = texts(required(j, "choices", where), where + ".choices");
    if (q.choices.size() < 2) throw ExerciseError(where + ".choices: give at least two choices");
    const json& a = required(j, "answer", where);
    auto index = [&](const json& v, const std::string& w) {
      if (v.is_string()) {
        const auto it = std::find(q.choices.begin(), q.choices.end(), v.get<std::string>());
        if (it == q.choices.end()) throw ExerciseError(w + ": '" + v.get<std::string>() + "' is not one of the choices", q.choices);
        return static_cast<int>(it - q.choices.begin());
      }
      const double x = number(v, w);
      if (x != static_cast<int>(x) || x < 0 || x >= static_cast<double>(q.choices.size()))
        throw ExerciseError(w + ": " + num(x) + " is not a choice; allowed: 0 to " + std::to_string(q.choices.size() - 1) +
                            " (0-based) or the choice's text");
      return static_cast<int>(x);
    };
    if (a.is_array()) {
      for (std::size_t i = 0; i < a.size(); ++i) q.correct.push_back(index(a[i], at(where + ".answer", i)));
      if (q.correct.empty()) throw ExerciseError(where + ".answer: name at least one correct choice");
    } else {
      q.correct.push_back(index(a, where + ".answer"));
    }
    std::sort(q.correct.begin(), q.correct.end());
    q.correct.erase(std::unique(q.correct.begin(), q.correct.end()), q.correct.end());
  } else {
    if (j.contains("answer")) (void)text(j.at("answer"), where + ".answer");  // a model answer for the instructor
    if (j.contains("tolerance") || j.contains("choices"))
      throw ExerciseError(where + ": a free-text question takes no 'tolerance' or 'choices'");
  }
  return q;
}

Solution parseSolution(const json& j, const Exercise& ex, const Task& t, const std::string& where) {
  onlyKeys(j, where, {"controller", "params", "answers", "why"});
  Solution s;
  s.controller = text(required(j, "controller", where), where + ".controller");
  if (j.contains("params")) s.params = solutionParams(j.at("params"), where + ".params");
  if (j.contains("answers")) {
    s.answers = j.at("answers");
    try {
      checkAnswers(t, s.answers);
    } catch (const ExerciseError& e) {
      throw ExerciseError(where + ".answers: " + e.what(), e.allowed());
    }
  }
  s.why = textOr(j, "why", where);
  try {
    (void)taskRunOptions(ex, t, s.controller, s.params);
  } catch (const ExerciseError& e) {
    throw ExerciseError(where + ": " + e.what(), e.allowed());
  }
  return s;
}

}  // namespace

std::string boundText(const Bound& b) {
  if (!b.relative) return num(b.value);
  return num(b.value) + " × the reference" + (b.task.empty() ? "" : " of task " + b.task);
}

std::string criterionName(const Criterion& c) {
  auto bounds = [&](const std::string& what) {
    std::string out;
    if (c.min && c.max && !c.min->relative && !c.max->relative)
      return num(c.min->value) + " ≤ " + what + " ≤ " + num(c.max->value);
    if (c.min) out = what + " ≥ " + boundText(*c.min);
    if (c.max) out += (out.empty() ? "" : ", ") + what + " ≤ " + boundText(*c.max);
    return out;
  };
  switch (c.kind) {
    case Criterion::Kind::metric: {
      std::string j;
      if (c.everyJoint) j = "all";
      else if (c.metric.reduce == studies::MetricRef::Reduce::joint) j = "joint " + std::to_string(c.metric.joint + 1);
      else {
        const std::string l = c.metric.label();
        j = l.substr(l.find('.') + 1);
      }
      return bounds(c.absolute ? "|" + c.metric.metric + "|[" + j + "]" : c.metric.metric + "[" + j + "]");
    }
    case Criterion::Kind::status:
      return c.statuses.size() == 1 ? "status = " + c.statuses[0] : "status ∈ {" + join(c.statuses) + "}";
    case Criterion::Kind::condition:
      if (c.condition == "all") return c.holds ? "every stability condition holds" : "a stability condition fails";
      return "condition " + c.condition + (c.holds ? " holds" : " fails");
    case Criterion::Kind::param:
      return bounds(c.param + (c.joint >= 0 ? "[joint " + std::to_string(c.joint + 1) + "]" : ""));
    case Criterion::Kind::signal: {
      std::string w;
      switch (c.reduce) {
        case Criterion::Reduce::final: w = c.signal + "(end)"; break;
        case Criterion::Reduce::at: w = c.signal + "(" + num(*c.at) + " s)"; break;
        case Criterion::Reduce::max: w = "max " + c.signal; break;
        case Criterion::Reduce::min: w = "min " + c.signal; break;
        case Criterion::Reduce::mean: w = "mean " + c.signal; break;
        case Criterion::Reduce::max_abs: w = "max |" + c.signal + "|"; break;
      }
      if (c.reduce != Criterion::Reduce::final && c.reduce != Criterion::Reduce::at && (c.from || c.to))
        w += " over [" + (c.from ? num(*c.from) : std::string("0")) + ", " + (c.to ? num(*c.to) : std::string("end")) + "] s";
      return (c.min || c.max) ? bounds(w) : w;
    }
  }
  return "?";
}

Task parseTask(const Exercise& ex, const json& j, const lab::Scenario& preset, const lab::ScenarioLibrary& lib,
               double defaultDuration, const std::string& where) {
  onlyKeys(j, where, {"id", "title", "instructions", "backend", "simulation_allowed", "plant", "duration", "controllers",
                      "criteria", "questions", "reference", "wrong"});
  (void)lib;
  Task t;
  t.id = text(required(j, "id", where), where + ".id");
  if (!std::regex_match(t.id, std::regex("^[a-z0-9][a-z0-9_-]{0,31}$")))
    throw ExerciseError(where + ".id: '" + t.id + "' is not a valid id; allowed: 1–32 of a–z 0–9 _ -, starting with a letter or digit");
  t.title = text(required(j, "title", where), where + ".title");
  t.instructions = textOr(j, "instructions", where);
  if (j.contains("backend")) t.backend = oneOf(j.at("backend"), where + ".backend", {"simulation", "hardware"});
  if (t.backend == "hardware" && preset.plantType != "servo")
    throw ExerciseError(where + ".backend: a hardware task needs a preset of the arm on its servos (plant type \"servo\"); '" +
                        preset.id + "' is of type \"" + preset.plantType + "\"");
  if (j.contains("simulation_allowed")) {
    if (!j.at("simulation_allowed").is_boolean()) throw ExerciseError(where + ".simulation_allowed: expected true or false");
    t.simulationAllowed = j.at("simulation_allowed").get<bool>();
  }
  t.duration = j.contains("duration") ? number(j.at("duration"), where + ".duration") : defaultDuration;
  if (!(t.duration > 0) || t.duration > 3600)
    throw ExerciseError(where + ".duration: " + num(t.duration) + " s is out of range; allowed: (0, 3600] s");
  if (j.contains("controllers")) {
    t.controllers = texts(j.at("controllers"), where + ".controllers");
    for (std::size_t i = 0; i < t.controllers.size(); ++i)
      if (std::find(ex.controllers.begin(), ex.controllers.end(), t.controllers[i]) == ex.controllers.end())
        throw ExerciseError(at(where + ".controllers", i) + ": '" + t.controllers[i] +
                                "' is not one of the exercise's controllers; allowed: " + join(ex.controllers),
                            ex.controllers);
    if (t.controllers.empty()) throw ExerciseError(where + ".controllers: name at least one controller");
  } else {
    t.controllers = ex.controllers;
  }
  if (j.contains("plant")) {
    const json& p = j.at("plant");
    if (!p.is_object() || p.empty())
      throw ExerciseError(where + ".plant: expected {quantity: {\"scale\": f} | {\"value\": x}} (e.g. {\"m1\": {\"scale\": 1.4}})");
    studies::PlantDesign d;
    try {
      // One plant: the study parser with a single sample of constant values.
      d = studies::parsePlants(json{{"count", 1}, {"vary", p}}, preset, where + ".plant");
    } catch (const lab::ScenarioError& e) {
      // The study parser names the field "<where>.plant.vary.<q>"; a task has no "vary".
      std::string m = e.what();
      const std::string from = where + ".plant.vary", to = where + ".plant";
      if (const auto k = m.find(from); k != std::string::npos) m.replace(k, from.size(), to);
      throw ExerciseError(m, e.allowed());
    }
    for (const auto& a : d.vary) {
      if (a.dim.kind != studies::Dimension::Kind::constant)
        throw ExerciseError(where + ".plant." + a.name + ": a task's plant change is one value: {\"scale\": f} or {\"value\": x}");
      t.plant.push_back(a);
      t.plantValues.push_back(a.dim.values[0]);
      t.plantText += (t.plantText.empty() ? "" : ", ") + a.name + (a.scale ? " × " : " = ") + num(a.dim.values[0]);
    }
  }
  const lab::Scenario s = taskScenario(t, preset);
  const Offer offer = offerOf(t, s);
  if (j.contains("criteria")) {
    const json& cs = j.at("criteria");
    if (!cs.is_array()) throw ExerciseError(where + ".criteria: expected a list of criteria");
    for (std::size_t i = 0; i < cs.size(); ++i) t.criteria.push_back(parseCriterion(cs[i], t, s, offer, at(where + ".criteria", i)));
  }
  if (j.contains("questions")) {
    const json& qs = j.at("questions");
    if (!qs.is_array()) throw ExerciseError(where + ".questions: expected a list of questions");
    std::set<std::string> ids;
    for (std::size_t i = 0; i < qs.size(); ++i) {
      t.questions.push_back(parseQuestion(qs[i], offer, t.duration, s.dof, at(where + ".questions", i)));
      if (!ids.insert(t.questions.back().id).second)
        throw ExerciseError(at(where + ".questions", i) + ".id: question '" + t.questions.back().id + "' appears twice");
    }
  }
  if (t.criteria.empty() && t.questions.empty())
    throw ExerciseError(where + ": a task needs criteria, questions or both");
  if (j.contains("reference")) t.reference = parseSolution(j.at("reference"), ex, t, where + ".reference");
  if (j.contains("wrong")) t.wrong = parseSolution(j.at("wrong"), ex, t, where + ".wrong");
  return t;
}

}  // namespace rl::exercises
