// Attempts and submissions of the teaching-lab exercises (db/src/exercises.cpp;
// tables exercise_attempts and exercise_submissions, migration "exercises").
//
//   exercise_attempts    — a run started for a task of an exercise: which
//                          exercise, task and version of the exercise (its
//                          hash). The student is the run's owner.
//   exercise_submissions — one run (or none, for a task of questions only)
//                          and the answers handed in for a task by a student,
//                          with its grade (JSON, as the grading engine gave
//                          it), its points, whether it was late, and an
//                          instructor's override (points and comment).
//
// A student's grade for a task is their latest submission's; the points that
// count are the override's when there is one.
#pragma once

#include "robustlab/db/database.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace rl::db {

struct Attempt {
  long long runId = 0;
  std::string exercise, task, exerciseHash, createdAt;
};

struct Submission {
  long long id = 0;
  std::string exercise, task;
  long long userId = 0;          // 0: the local user (no accounts)
  std::string student;           // the user's name at the time ("local" without accounts)
  std::string className;         // their class ("" when none)
  long long runId = 0;           // 0: no run (a task of questions only, or the run was deleted)
  nlohmann::json answers = nlohmann::json::object();
  std::string submittedAt;       // ISO 8601 UTC
  bool late = false;
  std::string exerciseHash;      // the exercise version it was graded against
  nlohmann::json grade;          // the grading engine's answer
  double points = 0, maxPoints = 0;
  bool passed = false, pending = false;
  std::optional<double> overridePoints;
  std::string overrideComment, overrideBy, overrideAt;

  double finalPoints() const { return overridePoints.value_or(points); }
  nlohmann::json json() const;
};

struct SubmissionFilter {
  std::string exercise, task;    // "" = any
  std::optional<long long> userId;
  std::optional<std::string> className;
  std::optional<long long> runId;  // submissions of this run
  bool latestOnly = false;       // one per (student, exercise, task): the latest
};

// Records that `runId` is an attempt at a task.
void addAttempt(Database& db, const Attempt& a);
std::optional<Attempt> attemptOf(Database& db, long long runId);

// Submissions so far by a student on a task (for the exercise's limit).
long long countSubmissions(Database& db, const std::string& exercise, const std::string& task, long long userId,
                           const std::string& student);
// Stores it (id and submittedAt filled in when empty) and returns it.
Submission addSubmission(Database& db, Submission s);
std::optional<Submission> getSubmission(Database& db, long long id);
// Newest first.
std::vector<Submission> listSubmissions(Database& db, const SubmissionFilter& f);
// An instructor's grade: `points` nullopt removes the override.
std::optional<Submission> overrideSubmission(Database& db, long long id, std::optional<double> points,
                                             const std::string& comment, const std::string& by);
// A new grade after the exercise changed.
void regradeSubmission(Database& db, long long id, const nlohmann::json& grade, double points, double maxPoints,
                       bool passed, bool pending, const std::string& exerciseHash);

}  // namespace rl::db
