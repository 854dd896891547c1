// Reading exercise JSON with errors that name the file and the field
// ("exercises/03/exercise.json: tasks[0].criteria[1].max: expected a number").
#pragma once

#include "robustlab/exercises/exercise.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace rl::exercises::detail {

using nlohmann::json;

std::string join(const std::vector<std::string>& v, const char* sep = ", ");
// Every key of an object must be one of `allowed`.
void onlyKeys(const json& j, const std::string& where, const std::vector<std::string>& allowed);
const json& required(const json& j, const char* key, const std::string& where);
double number(const json& v, const std::string& where);
std::string text(const json& v, const std::string& where);
std::string textOr(const json& j, const char* key, const std::string& where, const std::string& fallback = "");
std::vector<std::string> texts(const json& v, const std::string& where);
// One of `allowed`.
std::string oneOf(const json& v, const std::string& where, const std::vector<std::string>& allowed);
// A "[i]" suffix for a list element.
inline std::string at(const std::string& where, std::size_t i) { return where + "[" + std::to_string(i) + "]"; }
// Shortest decimal form ("1e3", "0.8").
std::string num(double v);

}  // namespace rl::exercises::detail
