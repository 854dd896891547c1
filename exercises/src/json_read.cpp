#include "json_read.hpp"

#include "robustlab/lab/numbers.hpp"

#include <algorithm>
#include <cmath>

namespace rl::exercises::detail {

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

void onlyKeys(const json& j, const std::string& where, const std::vector<std::string>& allowed) {
  if (!j.is_object()) throw ExerciseError(where + ": expected an object, got " + std::string(j.type_name()));
  for (const auto& [k, v] : j.items())
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
      throw ExerciseError(where + ": unknown field '" + k + "'; allowed: " + join(allowed), allowed);
}

const json& required(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw ExerciseError(where + ": missing field '" + key + "'");
  return j.at(key);
}

double number(const json& v, const std::string& where) {
  if (!v.is_number()) throw ExerciseError(where + ": expected a number, got " + std::string(v.type_name()));
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw ExerciseError(where + ": expected a finite number");
  return x;
}

std::string text(const json& v, const std::string& where) {
  if (!v.is_string()) throw ExerciseError(where + ": expected a string, got " + std::string(v.type_name()));
  return v.get<std::string>();
}

std::string textOr(const json& j, const char* key, const std::string& where, const std::string& fallback) {
  if (!j.contains(key)) return fallback;
  return text(j.at(key), where + "." + key);
}

std::vector<std::string> texts(const json& v, const std::string& where) {
  if (!v.is_array()) throw ExerciseError(where + ": expected a list of strings, got " + std::string(v.type_name()));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.size(); ++i) out.push_back(text(v[i], at(where, i)));
  return out;
}

std::string oneOf(const json& v, const std::string& where, const std::vector<std::string>& allowed) {
  if (!v.is_string()) throw ExerciseError(where + ": expected one of " + join(allowed), allowed);
  const std::string s = v.get<std::string>();
  if (std::find(allowed.begin(), allowed.end(), s) == allowed.end())
    throw ExerciseError(where + ": '" + s + "' is not allowed; allowed: " + join(allowed), allowed);
  return s;
}

std::string num(double v) { return lab::numparse::format(v); }

}  // namespace rl::exercises::detail
