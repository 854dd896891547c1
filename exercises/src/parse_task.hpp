// Parsing of an exercise's tasks: backend, plant change, criteria, questions
// and solutions (exercise.cpp calls parseTask for each).
#pragma once

#include "robustlab/exercises/exercise.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace rl::exercises {

Task parseTask(const Exercise& ex, const nlohmann::json& j, const lab::Scenario& preset, const lab::ScenarioLibrary& lib,
               double defaultDuration, const std::string& where);

// {name: number | [numbers]} as parameter values.
ctrl::ParamValues solutionParams(const nlohmann::json& j, const std::string& where);

// The text of a criterion as shown ("settling_time[joint 1] ≤ 1").
std::string criterionName(const Criterion& c);
std::string boundText(const Bound& b);

}  // namespace rl::exercises
