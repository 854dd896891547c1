#include "robustlab/studies/tune.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/studies/design.hpp"
#include "robustlab/studies/evaluate.hpp"
#include "robustlab/studies/runner.hpp"
#include "robustlab/studies/sampling.hpp"

#include <nlopt.hpp>

#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <thread>

namespace rl::studies {

using nlohmann::json;

const std::vector<std::string>& globalAlgorithms() {
  static const std::vector<std::string> v = {"GN_DIRECT_L", "GN_DIRECT", "GN_ORIG_DIRECT_L", "GN_ORIG_DIRECT",
                                             "GN_CRS2_LM", "GN_ISRES", "GN_ESCH"};
  return v;
}
const std::vector<std::string>& localAlgorithms() {
  static const std::vector<std::string> v = {"LN_COBYLA", "LN_BOBYQA", "LN_SBPLX", "LN_NELDERMEAD", "LN_PRAXIS"};
  return v;
}

namespace {

constexpr double kInfeasibleCost = 1000;
constexpr double kUndefinedCost = 1e6;

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

bool takesConstraints(const std::string& algorithm) {
  return algorithm == "LN_COBYLA" || algorithm == "GN_ISRES" || algorithm == "GN_ORIG_DIRECT" ||
         algorithm == "GN_ORIG_DIRECT_L";
}

std::optional<TuneStage> parseStage(const json& j, const char* key, const std::string& where,
                                    const std::vector<std::string>& allowed, TuneStage fallback) {
  if (!j.contains(key)) return fallback;
  const json& s = j.at(key);
  if (s.is_null()) return std::nullopt;
  const std::string w = where + "." + key;
  if (!s.is_object()) throw StudyError(w + ": expected {\"algorithm\": ..., \"evaluations\": n} or null");
  for (const auto& [k, v] : s.items())
    if (k != "algorithm" && k != "evaluations" && k != "tolerance")
      throw StudyError(w + ": unknown field '" + k + "'; allowed: algorithm, evaluations, tolerance");
  TuneStage st = fallback;
  if (s.contains("algorithm")) {
    if (!s.at("algorithm").is_string()) throw StudyError(w + ".algorithm: expected one of " + join(allowed), allowed);
    st.algorithm = s.at("algorithm").get<std::string>();
    if (std::find(allowed.begin(), allowed.end(), st.algorithm) == allowed.end())
      throw StudyError(w + ".algorithm: '" + st.algorithm + "'; allowed: " + join(allowed), allowed);
  }
  if (s.contains("evaluations")) {
    const json& e = s.at("evaluations");
    if (!e.is_number_integer() || e.get<long long>() < 1 || e.get<long long>() > 100000)
      throw StudyError(w + ".evaluations: " + e.dump() + "; allowed: 1 to 100000");
    st.evaluations = e.get<int>();
  }
  if (s.contains("tolerance")) {
    const json& t = s.at("tolerance");
    if (!t.is_number() || !(t.get<double>() > 0) || t.get<double>() >= 1)
      throw StudyError(w + ".tolerance: " + t.dump() + "; allowed: (0, 1)");
    st.tolerance = t.get<double>();
  }
  return st;
}

double toUnit(const Dimension& d, double v) {
  const double u = d.log ? (std::log(v) - std::log(d.min)) / (std::log(d.max) - std::log(d.min)) : (v - d.min) / (d.max - d.min);
  return std::clamp(u, 0.0, 1.0);
}

double fromUnit(const Dimension& d, double u) {
  u = std::clamp(u, 0.0, 1.0);
  if (u == 1.0) return d.max;
  return d.at(u);
}

}  // namespace

TuneSpec parseTune(const Study& study, const lab::ScenarioLibrary& lib) {
  const std::string where = "study '" + study.id + "'.tune";
  if (study.tune.is_null()) throw StudyError("study '" + study.id + "' has no 'tune' section (see docs/studies.md)");
  const json& j = study.tune;
  if (!j.is_object()) throw StudyError(where + ": expected an object");
  const std::vector<std::string> keys = {"gains", "start", "global", "local", "robust", "seed"};
  for (const auto& [k, v] : j.items())
    if (std::find(keys.begin(), keys.end(), k) == keys.end())
      throw StudyError(where + ": unknown field '" + k + "'; allowed: " + join(keys), keys);
  if (study.objectives.empty()) throw StudyError("study '" + study.id + "': tuning needs 'objectives' to minimise");
  const auto& s = lib.get(study.scenario);
  TuneSpec t;
  if (!j.contains("gains")) throw StudyError(where + ": missing field 'gains' (the ranges to search)");
  t.gains = parseGains(j.at("gains"), s, study.controller, where + ".gains");
  if (t.gains.empty()) throw StudyError(where + ".gains: give at least one gain to tune");
  for (const auto& a : t.gains)
    if (a.dim.kind != Dimension::Kind::range || a.dim.steps > 0)
      throw StudyError(where + ".gains." + a.name + ": a tuned gain needs a range {\"min\": a, \"max\": b[, \"log\": true]}");
  if (j.contains("start")) {
    const json& st = j.at("start");
    if (st.is_string() && st.get<std::string>() == "preset") {
    } else if (st.is_object()) {
      std::vector<double> x;
      for (const auto& a : t.gains) {
        if (!st.contains(a.name)) throw StudyError(where + ".start: missing '" + a.name + "' (give every tuned gain)");
        const json& v = st.at(a.name);
        if (!v.is_number() || v.get<double>() < a.dim.min || v.get<double>() > a.dim.max)
          throw StudyError(where + ".start." + a.name + ": " + v.dump() + "; allowed: [" + lab::formatNumber(a.dim.min) +
                           ", " + lab::formatNumber(a.dim.max) + "]");
        x.push_back(v.get<double>());
      }
      for (const auto& [k, v] : st.items())
        if (std::none_of(t.gains.begin(), t.gains.end(), [&](const GainAxis& a) { return a.name == k; }))
          throw StudyError(where + ".start." + k + ": not a tuned gain");
      t.start = x;
    } else {
      throw StudyError(where + ".start: expected \"preset\" or {gain: value}");
    }
  }
  t.global = parseStage(j, "global", where, globalAlgorithms(), {"GN_DIRECT_L", 100, 1e-6});
  t.local = parseStage(j, "local", where, localAlgorithms(), {"LN_COBYLA", 100, 1e-6});
  if (!t.global && !t.local) throw StudyError(where + ": 'global' and 'local' are both null: nothing to run");
  if (j.contains("robust")) {
    const json& r = j.at("robust");
    const std::string w = where + ".robust";
    if (!r.is_object() || !r.contains("plants"))
      throw StudyError(w + ": expected {\"aggregate\": \"worst\" | \"mean\", \"plants\": {\"count\": N, \"vary\": {...}}}");
    for (const auto& [k, v] : r.items())
      if (k != "aggregate" && k != "plants") throw StudyError(w + ": unknown field '" + k + "'; allowed: aggregate, plants");
    const std::string agg = r.value("aggregate", std::string("worst"));
    if (agg == "worst") t.aggregate = TuneSpec::Aggregate::worst;
    else if (agg == "mean") t.aggregate = TuneSpec::Aggregate::mean;
    else throw StudyError(w + ".aggregate: '" + agg + "'; allowed: worst, mean", {"worst", "mean"});
    t.plants = parsePlants(r.at("plants"), s, w + ".plants");
    if (t.plants.vary.empty()) throw StudyError(w + ".plants: give 'vary' (what is uncertain)");
    if (t.plants.count > 1000) throw StudyError(w + ".plants.count: allowed: at most 1000 plants per evaluation");
  }
  if (j.contains("seed")) {
    const json& sd = j.at("seed");
    if (!sd.is_number_integer() || sd.get<long long>() < 0) throw StudyError(where + ".seed: expected a whole number ≥ 0");
    t.seed = sd.get<std::uint64_t>();
  }
  return t;
}

namespace {

json pointJson(const TunePoint& p) {
  json objs = json::array();
  for (const auto& o : p.objectives) objs.push_back(o ? json(*o) : json());
  return {{"gains", p.gainJson},   {"params", p.gains},           {"objective", p.objective ? json(*p.objective) : json()},
          {"objectives", objs},    {"feasible", p.feasible},      {"conditions", p.conditions},
          {"violations", p.violations}, {"metrics", p.metrics}};
}

class Tuner {
 public:
  Tuner(const Study& study, const TuneSpec& spec, const lab::Scenario& s, db::StudyStore& store, long long studyId,
        const TuneOptions& opt)
      : study_(study), spec_(spec), store_(store), studyId_(studyId), opt_(opt) {
    base_ = expandedBase(study, s, spec.gains);
    if (spec.aggregate == TuneSpec::Aggregate::nominal) {
      plants_.push_back(s);
    } else {
      std::vector<const Dimension*> dims;
      for (const auto& a : spec.plants.vary) dims.push_back(&a.dim);
      const auto rows = samplePoints(dims, spec.plants.sampling, spec.plants.count, spec.plants.seed);
      for (const auto& row : rows) {
        plants_.push_back(applyPlant(s, spec.plants.vary, row));
        json pj = json::object();
        for (std::size_t k = 0; k < row.size(); ++k) pj[spec.plants.vary[k].name] = row[k];
        plantJson_.push_back(pj);
      }
    }
    seed_ = study.seeds.empty() ? static_cast<std::uint64_t>(s.raw.value("seed", 1.0)) : study.seeds.front();
  }

  // The preset's values of the tuned axes.
  std::vector<double> presetValues() const {
    std::vector<double> out;
    const auto& specs = ctrl::findController(study_.controller)->info.params;
    const auto& s = plants_.front();
    for (const auto& a : spec_.gains) {
      std::vector<double> v;
      if (auto it = base_.find(a.param); it != base_.end()) v = it->second;
      else if (const auto* cc = s.findController(study_.controller); cc && cc->params.count(a.param)) v = cc->params.at(a.param);
      else v = {ctrl::findSpec(specs, a.param)->defaultValue};
      out.push_back(a.joint >= 0 && static_cast<std::size_t>(a.joint) < v.size() ? v[static_cast<std::size_t>(a.joint)] : v.front());
    }
    return out;
  }

  // Evaluates one gain set over every plant; stores its runs.
  TunePoint evaluate(const std::vector<double>& values) {
    TunePoint p;
    p.gains = applyGains(base_, spec_.gains, values);
    p.gainJson = json::object();
    for (std::size_t k = 0; k < values.size(); ++k) p.gainJson[spec_.gains[k].name] = values[k];
    const long long point = evaluations_++;
    const std::size_t np = plants_.size();
    std::vector<db::StudyRunRecord> rows(np);
    std::vector<std::vector<ctrl::ConditionResult>> conds(np);
    std::vector<std::exception_ptr> errors(np);
    auto one = [&](std::size_t i) {
      try {
        RunRequest rq;
        rq.index = point * static_cast<long long>(np) + static_cast<long long>(i);
        rq.point = point;
        rq.plant = static_cast<long long>(i);
        rq.seed = seed_;
        rq.scenario = &plants_[i];
        rq.gains = p.gains;
        rq.gainJson = p.gainJson;
        rq.plantJson = i < plantJson_.size() ? plantJson_[i] : json::object();
        rows[i] = evaluateRun(study_, rq, nullptr, &conds[i]);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    };
    const int jobs = std::max(1, std::min<int>(opt_.jobs, static_cast<int>(np)));
    if (jobs == 1) {
      for (std::size_t i = 0; i < np; ++i) one(i);
    } else {
      std::atomic<std::size_t> next{0};
      std::vector<std::thread> threads;
      for (int t = 0; t < jobs; ++t)
        threads.emplace_back([&] {
          for (std::size_t i; (i = next.fetch_add(1)) < np;) one(i);
        });
      for (auto& t : threads) t.join();
    }
    for (const auto& e : errors)
      if (e) std::rethrow_exception(e);
    store_.insertRuns(studyId_, rows);

    // Aggregate over plants.
    const bool worst = spec_.aggregate != TuneSpec::Aggregate::mean;
    p.feasible = true;
    p.objectives.assign(study_.objectives.size(), std::nullopt);
    bool defined = true;
    std::vector<double> sums(study_.objectives.size(), 0.0);
    double jAgg = worst ? -INFINITY : 0.0;
    for (const auto& r : rows) {
      p.feasible = p.feasible && r.feasible;
      for (const auto& v : r.violations) {
        const std::string text = (np > 1 ? "plant " + std::to_string(r.plant) + ": " : std::string()) + v.get<std::string>();
        if (p.violations.size() < 20) p.violations.push_back(text);
      }
      if (!r.objective) {
        defined = false;
        continue;
      }
      jAgg = worst ? std::max(jAgg, *r.objective) : jAgg + *r.objective;
      for (std::size_t k = 0; k < sums.size(); ++k) {
        const json& v = r.objectives[k];
        if (!v.is_number()) continue;
        sums[k] = worst ? (r.plant == 0 ? v.get<double>() : std::max(sums[k], v.get<double>())) : sums[k] + v.get<double>();
      }
    }
    if (defined) {
      p.objective = worst ? jAgg : jAgg / static_cast<double>(np);
      for (std::size_t k = 0; k < sums.size(); ++k) p.objectives[k] = worst ? sums[k] : sums[k] / static_cast<double>(np);
    }
    p.metrics = rows.front().metrics;
    p.conditions = lab::conditionsJson(conds.front());
    // Condition margins (the same for every plant: they depend on the gains and the nominal model).
    margins_.clear();
    conditionsHold_ = true;
    for (const auto& c : conds.front()) {
      if (!counts(c.id)) continue;
      margins_.push_back(c.margin);
      conditionsHold_ = conditionsHold_ && c.holds;
    }
    // Non-condition infeasibility (divergence, bounds, undefined objective).
    otherInfeasible_ = false;
    for (const auto& r : rows)
      if (!r.feasible && (r.conditionsHold || r.violations.size() > countFailed(conds.front()))) otherInfeasible_ = true;
    double violation = 0;
    for (double m : margins_) violation += std::max(0.0, -m);
    p.cost = p.objective ? *p.objective : kUndefinedCost;
    if (!p.feasible) p.cost += kInfeasibleCost + violation;
    costWithoutConditions_ = (p.objective ? *p.objective : kUndefinedCost) + (otherInfeasible_ ? kInfeasibleCost : 0.0);

    if (p.feasible && p.objective && (!best_ || *p.objective < *best_->objective)) best_ = p;
    if (opt_.onProgress) opt_.onProgress({evaluations_, budget_, stage_, best_ ? best_->objective : std::nullopt});
    return p;
  }

  // NLopt's view: x in [0, 1]^n.
  double cost(const std::vector<double>& x, bool constrained) {
    if (error_) throw nlopt::forced_stop();
    if (opt_.stop && opt_.stop->load()) throw nlopt::forced_stop();
    try {
      evalAt(x);
    } catch (...) {
      error_ = std::current_exception();
      throw nlopt::forced_stop();
    }
    if (!lastBestX_ || lastCost_ < bestCost_) {
      bestCost_ = lastCost_;
      lastBestX_ = x;
    }
    return constrained ? lastCostUnconditioned_ : lastCost_;
  }
  double constraint(const std::vector<double>& x, std::size_t i) {
    if (error_) throw nlopt::forced_stop();
    try {
      evalAt(x);
    } catch (...) {
      error_ = std::current_exception();
      throw nlopt::forced_stop();
    }
    return i < lastMargins_.size() ? 1e-9 - lastMargins_[i] : 0.0;  // ≤ 0: margin > 0 holds
  }

  void evalAt(const std::vector<double>& x) {
    if (cachedX_ && *cachedX_ == x) return;
    std::vector<double> values(x.size());
    for (std::size_t k = 0; k < x.size(); ++k) values[k] = fromUnit(spec_.gains[k].dim, x[k]);
    const auto p = evaluate(values);
    cachedX_ = x;
    lastCost_ = p.cost;
    lastCostUnconditioned_ = costWithoutConditions_;
    lastMargins_ = margins_;
  }

  std::size_t conditionCount() {
    return margins_.size();
  }
  bool counts(const std::string& id) const {
    switch (study_.constraints.conditions) {
      case Constraints::Conditions::none: return false;
      case Constraints::Conditions::all: return true;
      case Constraints::Conditions::listed:
        return std::find(study_.constraints.conditionIds.begin(), study_.constraints.conditionIds.end(), id) !=
               study_.constraints.conditionIds.end();
    }
    return false;
  }
  std::size_t countFailed(const std::vector<ctrl::ConditionResult>& cs) const {
    std::size_t n = 0;
    for (const auto& c : cs) n += counts(c.id) && !c.holds;
    return n;
  }

  const Study& study_;
  const TuneSpec& spec_;
  db::StudyStore& store_;
  long long studyId_;
  const TuneOptions& opt_;
  ctrl::ParamValues base_;
  std::vector<lab::Scenario> plants_;
  std::vector<json> plantJson_;
  std::uint64_t seed_ = 1;
  int evaluations_ = 0, budget_ = 0;
  std::string stage_;
  std::optional<TunePoint> best_;
  std::vector<double> margins_, lastMargins_;
  bool conditionsHold_ = true, otherInfeasible_ = false;
  double costWithoutConditions_ = 0, lastCost_ = 0, lastCostUnconditioned_ = 0, bestCost_ = INFINITY;
  std::optional<std::vector<double>> cachedX_, lastBestX_;
  std::exception_ptr error_;
};

double nloptCost(const std::vector<double>& x, std::vector<double>&, void* data) {
  auto* t = static_cast<std::pair<Tuner*, bool>*>(data);
  return t->first->cost(x, t->second);
}

struct ConstraintData {
  Tuner* tuner;
  std::size_t index;
};
double nloptConstraint(const std::vector<double>& x, std::vector<double>&, void* data) {
  auto* c = static_cast<ConstraintData*>(data);
  return c->tuner->constraint(x, c->index);
}

std::string resultText(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "converged";
    case nlopt::STOPVAL_REACHED: return "reached the target value";
    case nlopt::FTOL_REACHED: return "converged (objective tolerance)";
    case nlopt::XTOL_REACHED: return "converged (gain tolerance)";
    case nlopt::MAXEVAL_REACHED: return "used its evaluations";
    case nlopt::MAXTIME_REACHED: return "ran out of time";
    default: return "ended (" + std::to_string(static_cast<int>(r)) + ")";
  }
}

}  // namespace

json TuneResult::json() const {
  nlohmann::json j = {{"evaluations", evaluations}, {"seconds", seconds}, {"message", message},
                      {"baseline", pointJson(baseline)}, {"best", best ? pointJson(*best) : nlohmann::json()}};
  if (best && best->objective && baseline.objective && *baseline.objective != 0)
    j["improvement"] = (*baseline.objective - *best->objective) / std::abs(*baseline.objective);
  return j;
}

TuneResult tune(const Study& study, const lab::ScenarioLibrary& lib, db::Database& db, const TuneOptions& opt) {
  const TuneSpec spec = parseTune(study, lib);
  const auto& s = lib.get(study.scenario);
  const int budget = 1 + (spec.global ? spec.global->evaluations : 0) + (spec.local ? spec.local->evaluations : 0);
  db::StudyStore store(db);
  db::StudyRecord rec;
  rec.name = study.id;
  rec.kind = "tune";
  rec.title = study.title;
  rec.scenario = study.scenario;
  rec.controller = study.controller;
  rec.hash = study.hash;
  rec.spec = study.raw;
  rec.total = budget;
  // A tuning is not resumed (its path depends on every evaluation): it replaces
  // the stored tuning of the same id.
  if (auto old = store.find(rec.name, rec.kind)) store.remove(old->id);
  rec = store.open(rec, false);

  const auto t0 = std::chrono::steady_clock::now();
  Tuner tuner(study, spec, s, store, rec.id, opt);
  tuner.budget_ = budget;
  TuneResult result;
  result.studyId = rec.id;
  tuner.stage_ = "preset";
  const auto preset = tuner.presetValues();
  result.baseline = tuner.evaluate(preset);
  tuner.best_.reset();  // the preset may lie outside the ranges: the result is a tuned point

  const std::size_t n = spec.gains.size();
  std::vector<double> x(n);
  const auto startValues = spec.start ? *spec.start : preset;
  for (std::size_t k = 0; k < n; ++k) x[k] = toUnit(spec.gains[k].dim, startValues[k]);
  nlopt::srand(static_cast<unsigned long>(spec.seed));
  std::vector<std::string> messages;

  auto runStage = [&](const TuneStage& stage, bool isGlobal) {
    nlopt::opt o(static_cast<nlopt::algorithm>(nlopt_algorithm_from_string(stage.algorithm.c_str())), static_cast<unsigned>(n));
    o.set_lower_bounds(std::vector<double>(n, 0.0));
    o.set_upper_bounds(std::vector<double>(n, 1.0));
    o.set_maxeval(stage.evaluations);
    if (!isGlobal) o.set_xtol_rel(stage.tolerance);
    if (!isGlobal && stage.algorithm != "LN_PRAXIS") o.set_initial_step(std::vector<double>(n, 0.1));
    const bool constrained = takesConstraints(stage.algorithm) && tuner.conditionCount() > 0;
    std::pair<Tuner*, bool> data{&tuner, constrained};
    o.set_min_objective(nloptCost, &data);
    std::vector<ConstraintData> cdata;
    if (constrained) {
      cdata.reserve(tuner.conditionCount());
      for (std::size_t i = 0; i < tuner.conditionCount(); ++i) cdata.push_back({&tuner, i});
      for (auto& c : cdata) o.add_inequality_constraint(nloptConstraint, &c, 1e-12);
    }
    tuner.stage_ = stage.algorithm;
    const int before = tuner.evaluations_;
    double f = 0;
    std::string how;
    try {
      how = resultText(o.optimize(x, f));
    } catch (const nlopt::forced_stop&) {
      how = "stopped";
    } catch (const nlopt::roundoff_limited&) {
      how = "stopped by round-off";
    } catch (const std::exception& e) {
      how = std::string("stopped: ") + e.what();
    }
    if (tuner.error_) std::rethrow_exception(tuner.error_);
    messages.push_back(stage.algorithm + " " + how + " after " + std::to_string(tuner.evaluations_ - before) + " evaluations");
    // Continue from the best point seen (feasible first).
    if (tuner.best_) {
      for (std::size_t k = 0; k < n; ++k)
        x[k] = toUnit(spec.gains[k].dim, tuner.best_->gainJson.at(spec.gains[k].name).get<double>());
    } else if (tuner.lastBestX_) {
      x = *tuner.lastBestX_;
    }
  };
  if (spec.global && !(opt.stop && opt.stop->load())) runStage(*spec.global, true);
  if (spec.local && !(opt.stop && opt.stop->load())) runStage(*spec.local, false);

  result.best = tuner.best_;
  result.evaluations = tuner.evaluations_;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& m : messages) result.message += (result.message.empty() ? "" : "; ") + m;
  if (opt.stop && opt.stop->load()) result.message += " (interrupted)";
  json res = result.json();
  res["aggregate"] = spec.aggregate == TuneSpec::Aggregate::nominal ? "nominal"
                     : spec.aggregate == TuneSpec::Aggregate::worst ? "worst"
                                                                     : "mean";
  res["plants"] = static_cast<long long>(tuner.plants_.size());
  store.setResult(rec.id, res);
  store.setStatus(rec.id, opt.stop && opt.stop->load() ? "interrupted" : "complete");
  db.checkpoint();
  return result;
}

}  // namespace rl::studies
