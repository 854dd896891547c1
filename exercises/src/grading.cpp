// The grading engine (robustlab/exercises/grading.hpp).
#include "robustlab/exercises/grading.hpp"

#include "json_read.hpp"
#include "parse_task.hpp"

#include "robustlab/studies/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <set>

namespace rl::exercises {

using nlohmann::json;
using namespace detail;

namespace {

constexpr double kEps = 1e-12;

std::vector<std::optional<double>> jointValues(const RunOutcome& o, const std::string& metric) {
  return studies::jointValues(o.metrics, metric);
}

// Why a metric is undefined on the joints that lack it ("joint 2: never enters the band").
std::string undefinedWhy(const Criterion& c, const RunOutcome& o) {
  const auto v = jointValues(o, c.metric.metric);
  if (v.empty()) return "the run has no metric " + c.metric.metric;
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i]) continue;
    if (c.metric.reduce == studies::MetricRef::Reduce::joint && static_cast<int>(i) != c.metric.joint) continue;
    std::string reason = "undefined";
    if (o.reasons.is_object() && o.reasons.contains(c.metric.metric)) {
      const json& r = o.reasons.at(c.metric.metric);
      if (r.is_array() && i < r.size() && r[i].is_string() && !r[i].get<std::string>().empty()) reason = r[i].get<std::string>();
    }
    const std::string name = i < o.joints.size() ? o.joints[i] : "joint " + std::to_string(i + 1);
    out += (out.empty() ? "" : "; ") + c.metric.metric + " of " + name + " is not defined: " + reason;
  }
  return out.empty() ? c.metric.metric + " is not defined" : out;
}

std::string endText(const RunOutcome& o) {
  std::string s = "the run " + (o.status == "stopped" ? std::string("was stopped") : o.status) + " at t = " + num(o.tEnd) + " s";
  if (!o.cause.empty() && o.status != "stopped") s += " (" + o.cause + ")";
  return s;
}

// A recorded signal reduced as the criterion says; nullopt with `why` otherwise.
std::optional<double> measureSignal(const Criterion& c, const RunOutcome& o, std::string& why) {
  if (!o.series) {
    why = "the run's samples are not available";
    return std::nullopt;
  }
  const int ch = o.series->channelIndex(c.signal);
  if (ch < 0) {
    why = "the run (" + o.controller + ") recorded no signal " + c.signal;
    return std::nullopt;
  }
  const std::size_t rows = o.series->published();
  if (rows == 0) {
    why = "the run recorded no samples";
    return std::nullopt;
  }
  const auto col = static_cast<std::size_t>(ch);
  if (c.reduce == Criterion::Reduce::final) return o.series->at(rows - 1, col);
  if (c.reduce == Criterion::Reduce::at) {
    // The last sample at or before t (samples are at multiples of Ts).
    std::size_t k = 0;
    while (k + 1 < rows && o.series->at(k + 1, 0) <= *c.at + 1e-9) ++k;
    return o.series->at(k, col);
  }
  const double from = c.from.value_or(-INFINITY), to = c.to.value_or(INFINITY);
  double acc = c.reduce == Criterion::Reduce::min ? INFINITY : c.reduce == Criterion::Reduce::mean ? 0.0 : -INFINITY;
  std::size_t n = 0;
  for (std::size_t k = 0; k < rows; ++k) {
    const double t = o.series->at(k, 0);
    if (t < from - 1e-9 || t > to + 1e-9) continue;
    const double v = o.series->at(k, col);
    switch (c.reduce) {
      case Criterion::Reduce::max: acc = std::max(acc, v); break;
      case Criterion::Reduce::min: acc = std::min(acc, v); break;
      case Criterion::Reduce::max_abs: acc = std::max(acc, std::abs(v)); break;
      default: acc += v; break;
    }
    ++n;
  }
  if (n == 0) {
    why = "the run has no samples in the window";
    return std::nullopt;
  }
  if (c.reduce == Criterion::Reduce::mean) acc /= static_cast<double>(n);
  return acc;
}

struct Checked {
  bool passed = true;
  std::string detail;
  json boundText = json::array();
  json boundValue = json::object();
};

// Checks `value` against the criterion's bounds, resolving relative ones with `resolve`.
template <class Resolve>
Checked checkBounds(const Criterion& c, const std::function<std::optional<double>(bool againstMax)>& measure,
                    Resolve resolve, json& measured) {
  Checked r;
  std::string shown;
  for (int side = 0; side < 2; ++side) {
    const auto& b = side == 0 ? c.min : c.max;
    if (!b) continue;
    const bool againstMax = side == 1;
    const auto v = measure(againstMax);
    if (v && (measured.is_null() || againstMax)) measured = *v;
    double bound = b->value;
    std::string bt = (againstMax ? "≤ " : "≥ ") + boundText(*b);
    if (b->relative) {
      std::string why;
      const auto ref = resolve(*b, againstMax, why);
      if (!ref) {
        r.passed = false;
        r.detail += (r.detail.empty() ? "" : "; ") + std::string("the reference solution's value could not be measured") +
                    (why.empty() ? "" : ": " + why);
        r.boundText.push_back(bt);
        continue;
      }
      bound = b->value * *ref;
      bt += " = " + num(bound);
    }
    r.boundText.push_back(bt);
    r.boundValue[againstMax ? "max" : "min"] = bound;
    if (!v) {
      r.passed = false;
      continue;
    }
    const double tol = kEps * std::max(1.0, std::abs(bound));
    const bool ok = againstMax ? *v <= bound + tol : *v >= bound - tol;
    if (!ok) {
      r.passed = false;
      r.detail += (r.detail.empty() ? "" : "; ") + std::string("measured ") + num(*v) + (againstMax ? " > " : " < ") + num(bound);
    }
  }
  return r;
}

std::string joinBounds(const json& a) {
  std::string out;
  for (const auto& s : a) out += (out.empty() ? "" : ", ") + s.get<std::string>();
  return out;
}

CriterionResult gradeCriterion(const Criterion& c, const Task& task, const RunOutcome* o, const ReferenceOutcome& reference) {
  CriterionResult r;
  r.name = c.name;
  r.kind = toString(c.kind);
  r.points = c.points;
  r.measured = nullptr;
  std::string detail;
  bool passed = false;
  if (!o) {
    detail = "no run was submitted";
  } else {
    switch (c.kind) {
      case Criterion::Kind::metric: {
        auto measure = [&](bool againstMax) { return measureMetric(c, *o, againstMax); };
        auto resolve = [&](const Bound& b, bool againstMax, std::string& why) -> std::optional<double> {
          if (!reference) return std::nullopt;
          std::optional<RunOutcome> ref;
          try {
            ref = reference(b.task.empty() ? task.id : b.task);
          } catch (const std::exception& e) {
            why = e.what();
            return std::nullopt;
          }
          if (!ref) return std::nullopt;
          return measureMetric(c, *ref, againstMax);
        };
        auto k = checkBounds(c, measure, resolve, r.measured);
        r.bound = joinBounds(k.boundText);
        r.boundValue = k.boundValue;
        r.perJoint = json::array();
        for (const auto& v : jointValues(*o, c.metric.metric)) r.perJoint.push_back(v ? json(*v) : json());
        passed = k.passed;
        detail = k.detail;
        if (r.measured.is_null()) detail = undefinedWhy(c, *o);
        if (o->status != "completed") {
          passed = false;
          detail = endText(*o) + ": its metrics cover only part of the task";
        }
        break;
      }
      case Criterion::Kind::status: {
        r.measured = o->status;
        r.bound = c.statuses.size() == 1 ? c.statuses[0] : "one of " + join(c.statuses);
        passed = std::find(c.statuses.begin(), c.statuses.end(), o->status) != c.statuses.end();
        if (!passed) detail = endText(*o);
        break;
      }
      case Criterion::Kind::condition: {
        r.bound = c.holds ? "holds" : "fails";
        bool any = false, all = true;
        double margin = INFINITY;
        std::string failing;
        for (const auto& cond : o->conditions) {
          const std::string id = cond.value("id", ""), eq = cond.value("equation", "");
          if (c.condition != "all" && id != c.condition && eq != c.condition) continue;
          any = true;
          const bool h = cond.value("holds", false);
          margin = std::min(margin, cond.value("margin", 0.0));
          if (!h) {
            all = false;
            failing += (failing.empty() ? "" : ", ") + eq + " " + cond.value("statement", id);
          }
        }
        if (!any) {
          detail = "the controller " + o->controller + " has no condition " + c.condition;
          break;
        }
        r.measured = all ? "holds" : "fails";
        if (std::isfinite(margin)) r.boundValue = {{"margin", margin}};
        passed = all == c.holds;
        detail = all ? "holds with margin " + num(margin) : "fails: " + failing + " (margin " + num(margin) + ")";
        break;
      }
      case Criterion::Kind::param: {
        std::vector<double> vals;
        if (o->params.is_object() && o->params.contains(c.param))
          for (const auto& v : o->params.at(c.param))
            if (v.is_number()) vals.push_back(v.get<double>());
        if (vals.empty()) {
          detail = "the run's controller (" + o->controller + ") has no parameter " + c.param;
          r.bound = "";
          break;
        }
        auto measure = [&](bool againstMax) -> std::optional<double> {
          if (c.joint >= 0) return vals[std::min<std::size_t>(static_cast<std::size_t>(c.joint), vals.size() - 1)];
          return againstMax ? *std::max_element(vals.begin(), vals.end()) : *std::min_element(vals.begin(), vals.end());
        };
        auto k = checkBounds(c, measure, [](const Bound&, bool, std::string&) { return std::optional<double>(); }, r.measured);
        r.bound = joinBounds(k.boundText);
        r.boundValue = k.boundValue;
        passed = k.passed;
        detail = k.detail;
        break;
      }
      case Criterion::Kind::signal: {
        std::string why;
        const auto v = measureSignal(c, *o, why);
        auto k = checkBounds(c, [&](bool) { return v; }, [](const Bound&, bool, std::string&) { return std::optional<double>(); }, r.measured);
        r.bound = joinBounds(k.boundText);
        r.boundValue = k.boundValue;
        passed = k.passed;
        detail = v ? k.detail : why;
        if (o->status != "completed") {
          passed = false;
          detail = endText(*o) + ": its signals cover only part of the task";
        }
        break;
      }
    }
  }
  r.passed = passed;
  r.earned = passed ? c.points : 0;
  r.feedback = passed ? c.passFeedback : c.failFeedback;
  r.bound = r.bound.is_null() ? json("") : r.bound;
  // The reason for a failure goes with the feedback as its own sentence.
  if (!passed && !detail.empty()) r.feedback = (r.feedback.empty() ? "" : r.feedback + " ") + "(" + detail + ")";
  else if (passed && !detail.empty() && c.kind == Criterion::Kind::condition && r.feedback.empty()) r.feedback = detail;
  return r;
}

std::optional<std::vector<int>> choiceIndices(const Question& q, const json& a) {
  std::vector<int> out;
  auto one = [&](const json& v) -> bool {
    if (v.is_number_integer() && v.get<long long>() >= 0 && v.get<long long>() < static_cast<long long>(q.choices.size())) {
      out.push_back(static_cast<int>(v.get<long long>()));
      return true;
    }
    if (v.is_string()) {
      const auto it = std::find(q.choices.begin(), q.choices.end(), v.get<std::string>());
      if (it == q.choices.end()) return false;
      out.push_back(static_cast<int>(it - q.choices.begin()));
      return true;
    }
    return false;
  };
  if (a.is_array()) {
    for (const auto& v : a)
      if (!one(v)) return std::nullopt;
  } else if (!one(a)) {
    return std::nullopt;
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

QuestionResult gradeQuestion(const Question& q, const RunOutcome* o, const json& answers) {
  QuestionResult r;
  r.id = q.id;
  r.kind = toString(q.kind);
  r.points = q.points;
  r.answer = answers.is_object() && answers.contains(q.id) ? answers.at(q.id) : json();
  std::string detail;
  bool answered = !r.answer.is_null() && !(r.answer.is_string() && r.answer.get<std::string>().empty());
  switch (q.kind) {
    case Question::Kind::number: {
      std::optional<double> expected = q.answer;
      if (q.fromRun) {
        std::string why;
        if (!o) why = "no run was submitted";
        else if (q.fromRun->kind == Criterion::Kind::signal) expected = measureSignal(*q.fromRun, *o, why);
        else {
          expected = measureMetric(*q.fromRun, *o, true);
          if (!expected) why = "your run has no value of " + q.fromRun->name;
        }
        if (!o) expected.reset();
        if (!expected) detail = "the value to compare with comes from your run: " + why;
      }
      if (expected) {
        const double tol = q.tolRelative ? q.tolerance * std::abs(*expected) : q.tolerance;
        r.expected = {{"value", *expected}, {"tolerance", tol}};
        if (!q.unit.empty()) r.expected["unit"] = q.unit;
      }
      if (!answered) {
        r.passed = false;
        detail = "not answered";
      } else if (!r.answer.is_number()) {
        r.passed = false;
        detail = "the answer is not a number";
      } else if (expected) {
        const double a = r.answer.get<double>();
        const double tol = r.expected["tolerance"].get<double>();
        r.passed = std::abs(a - *expected) <= tol + kEps * std::max(1.0, std::abs(*expected));
        if (!*r.passed) detail = "expected " + num(*expected) + " ± " + num(tol) + (q.unit.empty() ? "" : " " + q.unit);
      } else {
        r.passed = false;
      }
      break;
    }
    case Question::Kind::choice: {
      json names = json::array();
      for (int i : q.correct) names.push_back(q.choices[static_cast<std::size_t>(i)]);
      r.expected = names;
      if (!answered) {
        r.passed = false;
        detail = "not answered";
        break;
      }
      const auto got = choiceIndices(q, r.answer);
      r.passed = got && *got == q.correct;
      break;
    }
    case Question::Kind::text:
      if (!answered) {
        r.passed = false;
        detail = "not answered";
      }
      // else pending: the instructor grades it
      break;
  }
  r.earned = r.passed.value_or(false) ? q.points : 0;
  if (r.passed) r.feedback = *r.passed ? q.passFeedback : q.failFeedback;
  else r.feedback = "Your instructor will grade this answer.";
  if (r.passed && !*r.passed && !detail.empty()) r.feedback = (r.feedback.empty() ? "" : r.feedback + " ") + "(" + detail + ")";
  return r;
}

}  // namespace

std::optional<double> measureMetric(const Criterion& c, const RunOutcome& o, bool againstMax) {
  studies::MetricRef ref = c.metric;
  if (c.everyJoint) ref.reduce = againstMax ? studies::MetricRef::Reduce::max : studies::MetricRef::Reduce::min;
  auto values = jointValues(o, c.metric.metric);
  if (c.absolute)
    for (auto& x : values)
      if (x) x = std::abs(*x);
  auto v = studies::reduceValues(ref, values, std::nullopt);
  if (v && !std::isfinite(*v)) return std::nullopt;
  return v;
}

void checkAnswers(const Task& task, const json& answers) {
  if (answers.is_null()) return;
  if (!answers.is_object()) throw ExerciseError("answers: expected an object {question id: answer}");
  std::vector<std::string> ids;
  for (const auto& q : task.questions) ids.push_back(q.id);
  for (const auto& [k, v] : answers.items()) {
    const Question* q = nullptr;
    for (const auto& x : task.questions)
      if (x.id == k) q = &x;
    if (!q)
      throw ExerciseError("answers." + k + ": task '" + task.id + "' has no question '" + k + "'; allowed: " +
                              (ids.empty() ? std::string("none") : join(ids)),
                          ids);
    if (v.is_null()) continue;
    switch (q->kind) {
      case Question::Kind::number:
        if (!v.is_number() || !std::isfinite(v.get<double>()))
          throw ExerciseError("answers." + k + ": expected a number" + (q->unit.empty() ? "" : " (" + q->unit + ")"));
        break;
      case Question::Kind::choice:
        if (!choiceIndices(*q, v))
          throw ExerciseError("answers." + k + ": expected a choice: its number from 0 to " +
                                  std::to_string(q->choices.size() - 1) + " or its text (or a list of them)",
                              q->choices);
        break;
      case Question::Kind::text:
        if (!v.is_string()) throw ExerciseError("answers." + k + ": expected text");
        if (v.get<std::string>().size() > 10000) throw ExerciseError("answers." + k + ": at most 10000 characters");
        break;
    }
  }
}

Grade grade(const Exercise& ex, const Task& task, const RunOutcome* outcome, const json& answers,
            const ReferenceOutcome& reference) {
  Grade g;
  g.exercise = ex.id;
  g.task = task.id;
  g.runStatus = outcome ? outcome->status : "";
  bool all = true;
  for (const auto& c : task.criteria) {
    g.criteria.push_back(gradeCriterion(c, task, outcome, reference));
    all = all && g.criteria.back().passed;
  }
  for (const auto& q : task.questions) {
    g.questions.push_back(gradeQuestion(q, outcome, answers));
    const auto& r = g.questions.back();
    if (!r.passed) g.pending = true;
    else all = all && *r.passed;
  }
  for (const auto& c : g.criteria) {
    g.points += c.earned;
    g.maxPoints += c.points;
  }
  for (const auto& q : g.questions) {
    g.points += q.earned;
    g.maxPoints += q.points;
  }
  g.passed = all;
  if (outcome && task.backend == "hardware" && outcome->backend != "hardware") g.notes.push_back("ran on the simulated servos");
  return g;
}

json Grade::json() const {
  nlohmann::json cs = nlohmann::json::array(), qs = nlohmann::json::array();
  for (const auto& c : criteria)
    cs.push_back({{"name", c.name},
                  {"kind", c.kind},
                  {"measured", c.measured},
                  {"bound", c.bound},
                  {"bound_value", c.boundValue},
                  {"per_joint", c.perJoint},
                  {"passed", c.passed},
                  {"points", c.points},
                  {"earned", c.earned},
                  {"feedback", c.feedback}});
  for (const auto& q : questions)
    qs.push_back({{"id", q.id},
                  {"kind", q.kind},
                  {"answer", q.answer},
                  {"expected", q.expected},
                  {"passed", q.passed ? nlohmann::json(*q.passed) : nlohmann::json()},
                  {"points", q.points},
                  {"earned", q.earned},
                  {"feedback", q.feedback}});
  return {{"exercise", exercise}, {"task", task},         {"points", points},     {"max_points", maxPoints},
          {"passed", passed},     {"pending", pending},   {"run_status", runStatus.empty() ? nlohmann::json() : nlohmann::json(runStatus)},
          {"notes", notes},       {"criteria", cs},       {"questions", qs}};
}

}  // namespace rl::exercises
