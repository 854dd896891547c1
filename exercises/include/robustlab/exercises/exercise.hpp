// Teaching-lab exercises as data: one folder per exercise under exercises/
// (exercises/<id>/exercise.json, optionally with the instructions in a
// Markdown file beside it). The format is documented in docs/exercises.md;
// parseExercise() validates a file against the preset library, the controller
// registry and the plant model, and every error names the file, the field,
// what was wrong and what is allowed.
//
// An exercise fixes a preset, the controllers a student may use, which of
// their parameters the student may set (and the range for each; every other
// parameter is locked at the exercise's or the preset's value), and a list of
// tasks. A task names its backend, an optional change of the preset's plant
// (+40 % mass, a payload), its duration, pass criteria on the run's metrics,
// status, stability conditions, gains and signals, optional short questions,
// a reference solution that passes and a typical wrong answer that fails.
#pragma once

#include "robustlab/controllers/params.hpp"
#include "robustlab/lab/scenario.hpp"
#include "robustlab/studies/study.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace rl::exercises {

// An exercise file that does not fit: "exercises/03-robustness/exercise.json:
// tasks[1].criteria[0].max: ...". Derives from the preset error so that labctl
// and labd report it as bad input (exit 2 / HTTP 400).
class ExerciseError : public lab::ScenarioError {
 public:
  using lab::ScenarioError::ScenarioError;
};

// A bound of a criterion: a number, or a multiple of the same measure on a
// reference run ("masse ≤ 0.8 × masse of the reference gains").
struct Bound {
  double value = 0;            // the number, or the factor when relative
  bool relative = false;
  std::string task;            // relative: whose reference solution ("" = this task's)
};

// One pass criterion of a task.
struct Criterion {
  enum class Kind { metric, status, condition, param, signal };
  Kind kind = Kind::metric;
  std::string name;            // shown to the student ("settling_time[joint 1] ≤ 1 s")
  double points = 1;
  std::string passFeedback, failFeedback;

  // metric: a metric of the run, on one joint or reduced over the joints.
  // "all" means every joint must meet the bound (the worst joint is measured).
  studies::MetricRef metric;
  bool everyJoint = false;     // "joint": "all"
  bool absolute = false;       // "abs": true — bounds on |value| (signed metrics such as e_ss)
  // metric, param, signal: the bounds (either or both).
  std::optional<Bound> min, max;
  // status: the statuses that pass.
  std::vector<std::string> statuses;
  // condition: a stability condition by equation ("(2.29)") or id, or "all".
  std::string condition;
  bool holds = true;
  // param: a starting gain, one joint (0-based) or every entry (−1).
  std::string param;
  int joint = -1;
  // signal: a recorded channel ("khat1", "s2", "tau1") reduced over [from, to].
  std::string signal;
  enum class Reduce { final, max, min, mean, max_abs, at } reduce = Reduce::final;
  std::optional<double> from, to, at;
};

// A short question of a task.
struct Question {
  enum class Kind { number, choice, text };
  Kind kind = Kind::number;
  std::string id, text;        // text: Markdown
  double points = 1;
  std::string passFeedback, failFeedback;
  // number: the answer and its tolerance (absolute, or relative when tolRelative)
  // — or the value the submitted run measured: a signal or a metric (a
  // criterion of kind signal or metric without bounds).
  double answer = 0, tolerance = 0;
  bool tolRelative = false;
  std::optional<Criterion> fromRun;
  std::string unit;
  // choice: the options and the indices that are correct (0-based).
  std::vector<std::string> choices;
  std::vector<int> correct;
};

// What a solution (the reference or the typical wrong answer) sets.
struct Solution {
  std::string controller;
  ctrl::ParamValues params;                   // over the locked and preset values
  nlohmann::json answers = nlohmann::json::object();  // {question id: answer}
  std::string why;                            // the wrong answer: what mistake it shows
};

struct Task {
  std::string id, title, instructions;        // instructions: Markdown
  std::string backend = "simulation";         // "simulation" | "hardware"
  bool simulationAllowed = true;              // hardware tasks: a run on the simulated servos counts too
  std::vector<studies::PlantAxis> plant;      // change of the preset's plant
  std::vector<double> plantValues;            // one per axis
  std::string plantText;                      // "m1 × 1.6, m2 × 1.4"
  double duration = 0;                        // s
  std::vector<std::string> controllers;       // the exercise's, or a subset
  std::vector<Criterion> criteria;
  std::vector<Question> questions;
  std::optional<Solution> reference, wrong;
  double maxPoints() const;
  bool needsRun() const { return !criteria.empty(); }
  bool needsSeries() const;
};

// Per controller: which parameters the student may set and their ranges.
struct ParamRange {
  double min = 0, max = 0;
};

struct Exercise {
  std::string id, title, course, summary;
  int order = 0;
  std::vector<std::string> goals;
  std::string instructions;                   // Markdown with $…$ / $$…$$ equations
  std::string scenario;                       // preset id
  std::vector<std::string> controllers;
  std::map<std::string, std::map<std::string, ParamRange>> editable;  // controller → param → range
  std::map<std::string, ctrl::ParamValues> locked;                    // controller → values over the preset's
  std::string deadline;                       // ISO 8601 UTC, "" = none
  int submissions = 0;                        // allowed per task and student; 0 = unlimited
  std::vector<Task> tasks;
  std::filesystem::path file;                 // where it was read from
  nlohmann::json raw;                         // the file as read (instructions inlined)
  std::string hash;                           // of what determines the grades (hex)

  const Task* findTask(const std::string& taskId) const;
  std::vector<std::string> taskIds() const;
  double maxPoints() const;
};

// Validates one exercise (raw JSON with the instructions already read) against
// the presets. `where` names it in errors (the file). Throws ExerciseError.
Exercise parseExercise(const nlohmann::json& j, const lab::ScenarioLibrary& lib, const std::string& where);
// Reads exercises/<id>/exercise.json (and its instructions file). Throws ExerciseError.
Exercise loadExercise(const std::filesystem::path& dir, const lab::ScenarioLibrary& lib);

// Directory of the shipped exercises: $ROBUSTLAB_EXERCISES, else the source tree's.
std::filesystem::path defaultExerciseDir();

class ExerciseLibrary {
 public:
  // Every sub-folder holding an exercise.json, ordered by (order, id).
  ExerciseLibrary(const lab::ScenarioLibrary& lib, const std::filesystem::path& dir = defaultExerciseDir());
  const std::vector<Exercise>& all() const { return exercises_; }
  const Exercise* find(const std::string& id) const;
  // Throws ExerciseError listing the valid ids.
  const Exercise& get(const std::string& id) const;
  std::vector<std::string> ids() const;

 private:
  std::vector<Exercise> exercises_;
};

// The catalogue entry (GET /api/exercises, labctl exercises --json).
nlohmann::json exerciseSummary(const Exercise& e);
// The whole exercise as a student sees it (reference and wrong solutions left
// out unless `withSolutions`).
nlohmann::json exerciseJson(const Exercise& e, const lab::ScenarioLibrary& lib, bool withSolutions);

const char* toString(Criterion::Kind k);
const char* toString(Question::Kind k);

}  // namespace rl::exercises
