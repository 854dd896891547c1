// The grading engine: a task's criteria and questions applied to what a run
// did (its status, metrics per joint, stability conditions of its gains, its
// gains and, where a criterion asks, its recorded signals) and to the
// student's answers. Pure: the same outcome and answers always give the same
// grade; nothing here runs a simulation or touches the database.
//
// Rules (docs/exercises.md, "Grading"):
//   - metric, signal: measured on a run that completed; a run that diverged,
//     failed or was stopped fails them with the reason (its numbers cover only
//     part of the task). An undefined metric (never settles, …) fails with the
//     metric's own reason.
//   - "joint": "all" measures the worst joint: the largest value against a
//     maximum, the smallest against a minimum.
//   - a relative bound (× the reference) is measured on the reference
//     solution's run of the named task; when that is not available the
//     criterion fails and says so.
//   - bounds are inclusive: settling_time ≤ 1.0 passes at exactly 1.0.
//   - free-text questions are pending until the instructor grades them.
#pragma once

#include "robustlab/exercises/exercise.hpp"
#include "robustlab/lab/recorder.hpp"

#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rl::db {
struct RunRecord;
}
namespace rl::lab {
class Run;
}

namespace rl::exercises {

// What a run did, as the grader sees it (from a finished lab::Run or a stored run).
struct RunOutcome {
  long long runId = 0;                     // 0: not stored (labctl exercises check)
  std::string scenario, controller, backend = "sim", status, cause;
  double tEnd = 0, duration = 0;
  nlohmann::json params = nlohmann::json::object();      // starting gains {name: [values]}
  int gainChanges = 0;                                   // changes during the run
  nlohmann::json metrics = nlohmann::json::object();     // {metric: [per joint, null when undefined]}
  nlohmann::json reasons = nlohmann::json::object();     // {metric: [per joint reason]}
  std::vector<std::string> joints;
  nlohmann::json conditions = nlohmann::json::array();   // [{id, equation, statement, holds, margin, detail}]
  std::shared_ptr<const lab::Recorder> series;           // when a criterion reads signals
};

RunOutcome outcomeOf(const lab::Run& run);
// `series` may be null when the task reads no signal.
RunOutcome outcomeOf(const db::RunRecord& record, std::shared_ptr<const lab::Recorder> series = nullptr);

struct CriterionResult {
  std::string name, kind;
  nlohmann::json measured;   // number, string, bool, or null when it could not be measured
  nlohmann::json bound;      // "≤ 1", "completed", "holds", …, as text; and boundValue
  nlohmann::json boundValue; // the numeric bound where there is one
  nlohmann::json perJoint;   // metric criteria: the joints' values
  bool passed = false;
  double points = 0, earned = 0;
  std::string feedback;      // the task's pass or fail text, and why it failed
};

struct QuestionResult {
  std::string id, kind;
  nlohmann::json answer;     // as given (null when not answered)
  nlohmann::json expected;   // number questions: the value (with tolerance) — shown after grading
  std::optional<bool> passed;  // nullopt: pending (free text, for the instructor)
  double points = 0, earned = 0;
  std::string feedback;
};

struct Grade {
  std::string exercise, task;
  std::vector<CriterionResult> criteria;
  std::vector<QuestionResult> questions;
  double points = 0, maxPoints = 0;
  bool passed = false;       // every criterion and every graded question passed
  bool pending = false;      // a free-text answer awaits the instructor
  std::string runStatus;     // of the graded run ("" when the task needs none)
  std::vector<std::string> notes;  // e.g. "ran on the simulated servos"
  nlohmann::json json() const;
};

// The reference solution's outcome of task `taskId` (for relative bounds);
// nullopt when the task has none. It may throw when the reference could not
// be run: the criterion fails and its detail says why.
using ReferenceOutcome = std::function<std::optional<RunOutcome>(const std::string& taskId)>;

// Grades one task. `outcome` may be null for a task without criteria.
Grade grade(const Exercise& ex, const Task& task, const RunOutcome* outcome, const nlohmann::json& answers,
            const ReferenceOutcome& reference);

// Checks the shape of the answers against the task's questions (unknown ids,
// wrong types, choice out of range). Throws ExerciseError naming the question.
void checkAnswers(const Task& task, const nlohmann::json& answers);

// The measured value of a metric criterion on an outcome (exposed for tests
// and the class view): the worst joint for "all", nullopt when undefined.
std::optional<double> measureMetric(const Criterion& c, const RunOutcome& o, bool againstMax);

}  // namespace rl::exercises
