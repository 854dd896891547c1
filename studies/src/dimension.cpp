// The dimensions of a study's design: constants, value lists, ranges and
// distributions (robustlab/studies/study.hpp).
#include "study_read.hpp"

#include "robustlab/studies/sampling.hpp"

#include <limits>

namespace rl::studies {

using namespace detail;

std::vector<double> Dimension::levels() const {
  if (kind == Kind::constant || kind == Kind::values) return values;
  if (kind != Kind::range || steps <= 0) return {};
  std::vector<double> out(static_cast<std::size_t>(steps));
  for (int i = 0; i < steps; ++i) {
    const double a = steps == 1 ? 0.0 : static_cast<double>(i) / (steps - 1);
    out[static_cast<std::size_t>(i)] =
        log ? std::exp(std::log(min) + a * (std::log(max) - std::log(min))) : min + a * (max - min);
  }
  out.front() = min;
  out.back() = steps == 1 ? min : max;
  return out;
}

double Dimension::at(double u) const {
  u = std::clamp(u, 0.0, std::nextafter(1.0, 0.0));
  if (discrete()) {
    const auto lv = levels();
    const auto i = std::min(lv.size() - 1, static_cast<std::size_t>(u * static_cast<double>(lv.size())));
    return lv[i];
  }
  if (kind == Kind::range)
    return log ? std::exp(std::log(min) + u * (std::log(max) - std::log(min))) : min + u * (max - min);
  // Truncated normal by its inverse CDF.
  const double a = std::isfinite(min) ? normalCdf((min - mean) / sd) : 0.0;
  const double b = std::isfinite(max) ? normalCdf((max - mean) / sd) : 1.0;
  const double p = std::clamp(a + u * (b - a), 1e-300, 1.0 - 1e-16);
  return std::clamp(mean + sd * normalQuantile(p), min, max);
}

double Dimension::lowest() const {
  if (kind == Kind::constant || kind == Kind::values) return *std::min_element(values.begin(), values.end());
  return min;
}

double Dimension::highest() const {
  if (kind == Kind::constant || kind == Kind::values) return *std::max_element(values.begin(), values.end());
  return max;
}

Dimension parseDimension(const json& j, const std::string& where) {
  Dimension d;
  const std::string forms =
      "a number, a list of values, {\"values\": [...]}, {\"min\": a, \"max\": b[, \"steps\": n][, \"log\": true]}, "
      "{\"uniform\": [a, b]} or {\"normal\": [mean, sd][, \"min\": a][, \"max\": b]}";
  if (j.is_number()) {
    d.kind = Dimension::Kind::constant;
    d.values = {number(j, where)};
    return d;
  }
  auto list = [&](const json& a, const std::string& w) {
    if (!a.is_array() || a.empty()) throw StudyError(w + ": expected a non-empty list of numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < a.size(); ++i) out.push_back(number(a[i], w + "[" + std::to_string(i) + "]"));
    return out;
  };
  if (j.is_array()) {
    d.kind = Dimension::Kind::values;
    d.values = list(j, where);
    return d;
  }
  if (!j.is_object()) throw StudyError(where + ": expected " + forms);
  onlyKeys(j, where, {"values", "min", "max", "steps", "log", "uniform", "normal"});
  if (j.contains("values")) {
    if (j.size() != 1) throw StudyError(where + ": 'values' stands alone; expected " + forms);
    d.kind = Dimension::Kind::values;
    d.values = list(j.at("values"), where + ".values");
    return d;
  }
  if (j.contains("normal")) {
    const auto mv = list(j.at("normal"), where + ".normal");
    if (mv.size() != 2 || !(mv[1] > 0)) throw StudyError(where + ".normal: expected [mean, sd] with sd > 0");
    if (j.contains("steps") || j.contains("log") || j.contains("uniform"))
      throw StudyError(where + ": a normal distribution takes only 'min' and 'max' (truncation)");
    d.kind = Dimension::Kind::normal;
    d.mean = mv[0];
    d.sd = mv[1];
    d.min = j.contains("min") ? number(j.at("min"), where + ".min") : -std::numeric_limits<double>::infinity();
    d.max = j.contains("max") ? number(j.at("max"), where + ".max") : std::numeric_limits<double>::infinity();
    if (!(d.min < d.max)) throw StudyError(where + ": min must be below max");
    return d;
  }
  d.kind = Dimension::Kind::range;
  if (j.contains("uniform")) {
    if (j.contains("min") || j.contains("max"))
      throw StudyError(where + ": give either 'uniform': [a, b] or 'min' and 'max'");
    const auto ab = list(j.at("uniform"), where + ".uniform");
    if (ab.size() != 2) throw StudyError(where + ".uniform: expected [min, max]");
    d.min = ab[0];
    d.max = ab[1];
  } else {
    if (!j.contains("min") || !j.contains("max")) throw StudyError(where + ": a range needs 'min' and 'max'; expected " + forms);
    d.min = number(j.at("min"), where + ".min");
    d.max = number(j.at("max"), where + ".max");
  }
  if (!(d.min < d.max)) throw StudyError(where + ": min (" + std::to_string(d.min) + ") must be below max (" + std::to_string(d.max) + ")");
  if (j.contains("steps")) d.steps = static_cast<int>(integer(j.at("steps"), where + ".steps", 2, 100000));
  if (j.contains("log")) {
    if (!j.at("log").is_boolean()) throw StudyError(where + ".log: expected true or false");
    d.log = j.at("log").get<bool>();
    if (d.log && !(d.min > 0)) throw StudyError(where + ": a log range needs min > 0");
  }
  return d;
}

}  // namespace rl::studies
