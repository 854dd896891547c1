// Running a task: the preset with the task's plant change, the gains a
// student may set (the rest locked), and the reference solution and typical
// wrong answer of each task run and graded (`labctl exercises check`, the
// instructor's preview, relative bounds).
#pragma once

#include "robustlab/exercises/exercise.hpp"
#include "robustlab/exercises/grading.hpp"
#include "robustlab/lab/run.hpp"

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace rl::exercises {

// The preset of a task: the exercise's, with the task's plant change applied.
// Throws ExerciseError.
lab::Scenario taskScenario(const Task& task, const lab::Scenario& preset);

// The run options of a run started for `task` with `controller` and the
// student's `params`: the controller must be one the task allows, every
// parameter one the student may set and inside its range; the locked values
// go under them, the task's duration is fixed. Throws ExerciseError naming the
// parameter and what is allowed.
lab::RunOptions taskRunOptions(const Exercise& ex, const Task& task, const std::string& controller,
                               const ctrl::ParamValues& params);

// The same check on gains a run already started with (a submission): every
// locked parameter at its locked or preset value, every other one in its
// range. Returns the problems (empty: it is a run of this task).
std::vector<std::string> runProblems(const Exercise& ex, const Task& task, const lab::Scenario& preset,
                                     const RunOutcome& run);

// Runs a solution of a task to the end on the simulation; the outcome keeps the series.
struct SolutionRun {
  std::shared_ptr<lab::Scenario> scenario;  // the task's preset, which the run points to
  std::shared_ptr<lab::Run> run;
  RunOutcome outcome;
  double seconds = 0;  // wall-clock time it took
};
SolutionRun runSolution(const Exercise& ex, const Task& task, const Solution& solution, const lab::ScenarioLibrary& lib);

// Reference outcomes, computed once per (exercise hash, task) and kept. Thread-safe.
class ReferenceCache {
 public:
  explicit ReferenceCache(const lab::ScenarioLibrary& lib) : lib_(lib) {}
  // The reference solution's outcome; nullopt when the task has none (or needs
  // no run). Throws ExerciseError saying why when the reference could not be
  // run — the failure is kept like an outcome (it is the same every time for
  // the same exercise hash) and thrown again on every call.
  std::optional<RunOutcome> get(const Exercise& ex, const std::string& taskId);
  ReferenceOutcome provider(const Exercise& ex) {
    return [this, &ex](const std::string& t) { return get(ex, t); };
  }

 private:
  const lab::ScenarioLibrary& lib_;
  std::mutex mutex_;
  struct Entry {
    std::optional<RunOutcome> outcome;
    std::string error;  // why the reference could not be run ("" when it ran or there is none)
  };
  std::map<std::string, Entry> cache_;
};

// `labctl exercises check`: the reference solution and the wrong answer of
// every task, graded.
struct TaskCheck {
  std::string task;
  std::optional<Grade> reference, wrong;
  double referenceSeconds = 0, wrongSeconds = 0;
  std::vector<std::string> problems;  // a reference that does not pass, a wrong answer that does
  bool ok() const { return problems.empty(); }
};
std::vector<TaskCheck> checkExercise(const Exercise& ex, const lab::ScenarioLibrary& lib, ReferenceCache& cache);

// Grades a solution as the student's run and answers would be graded.
Grade gradeSolution(const Exercise& ex, const Task& task, const Solution& solution, const lab::ScenarioLibrary& lib,
                    ReferenceCache& cache, double* seconds = nullptr);

}  // namespace rl::exercises
