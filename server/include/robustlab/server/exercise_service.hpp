// The exercises as labd serves them (handlers_exercises.cpp): the library read
// at start-up (labd --exercises DIR), each task's preset with its plant change
// (kept for the lifetime of labd: a run points to its scenario), and the
// reference solutions' outcomes for relative bounds, computed once.
#pragma once

#include "robustlab/exercises/solve.hpp"

#include <map>
#include <memory>
#include <string>

namespace rl::server {

class ExerciseService {
 public:
  // Throws exercises::ExerciseError when a file does not validate.
  ExerciseService(const lab::ScenarioLibrary& lib, const std::filesystem::path& dir);

  const exercises::ExerciseLibrary& library() const { return library_; }
  exercises::ReferenceCache& references() { return cache_; }
  // The preset of a task with its plant change (stable address).
  const lab::Scenario& scenarioOf(const exercises::Exercise& e, const exercises::Task& t) const;

 private:
  exercises::ExerciseLibrary library_;
  exercises::ReferenceCache cache_;
  std::map<std::string, std::unique_ptr<lab::Scenario>> scenarios_;  // "exercise/task"
};

}  // namespace rl::server
