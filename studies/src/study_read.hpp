// The study file's JSON readers, shared by the study parser (study.cpp), the
// metric-reference and joint-name parsers (study_axes.cpp) and the design
// dimensions (dimension.cpp). Each throws StudyError naming the field.
#pragma once

#include "robustlab/studies/study.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace rl::studies::detail {

using nlohmann::json;

inline std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// Every key of an object must be one of `allowed`.
inline void onlyKeys(const json& j, const std::string& where, const std::vector<std::string>& allowed) {
  if (!j.is_object()) throw StudyError(where + ": expected an object");
  for (const auto& [k, v] : j.items())
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
      throw StudyError(where + ": unknown field '" + k + "'; allowed: " + join(allowed), allowed);
}

inline double number(const json& v, const std::string& where) {
  if (!v.is_number()) throw StudyError(where + ": expected a number, got " + std::string(v.type_name()));
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw StudyError(where + ": expected a finite number");
  return x;
}

inline long long integer(const json& v, const std::string& where, long long lo, long long hi) {
  if (!v.is_number_integer() && !(v.is_number() && v.get<double>() == std::floor(v.get<double>())))
    throw StudyError(where + ": expected a whole number, got " + v.dump());
  const double x = v.get<double>();
  if (x < static_cast<double>(lo) || x > static_cast<double>(hi))
    throw StudyError(where + ": " + v.dump() + " is out of range; allowed: " + std::to_string(lo) + " to " +
                     std::to_string(hi));
  return static_cast<long long>(x);
}

inline std::string text(const json& j, const char* key, const std::string& where, const std::string& fallback = "") {
  if (!j.contains(key)) return fallback;
  if (!j.at(key).is_string()) throw StudyError(where + "." + key + ": expected a string");
  return j.at(key).get<std::string>();
}

// "name" or "name[j]" (j from 1): the name and the 0-based joint (−1 when absent).
std::pair<std::string, int> splitJoint(const std::string& key, int dof, const std::string& where);

// {metric, joint} or {metric, axis}; `sc` null: joint space only (the exercises' criteria).
MetricRef metricRefOf(const json& j, int dof, const lab::Scenario* sc, const std::string& where);

}  // namespace rl::studies::detail
