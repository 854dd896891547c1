// The attempts and submissions store (db/src/exercises.cpp) in a fresh database:
// a run's attempt, the count per student and task, the latest submission per
// student, overrides, regrading, and a deleted run leaving its submission.
#include "robustlab/db/exercises.hpp"

#include <gtest/gtest.h>

#include <stdlib.h>

#include <filesystem>

namespace rl::db {
namespace {

struct TempDb {
  std::filesystem::path dir;
  TempDb() {
    char tmpl[] = "/tmp/rl-exstore-XXXXXX";
    dir = mkdtemp(tmpl);
  }
  ~TempDb() { std::filesystem::remove_all(dir); }
};

long long someRun(Database& db) {
  RunRecord r;
  r.scenario = "ch2-regulation";
  r.controller = "ibsmc";
  r.mode = "fast";
  r.speed = 1;
  r.duration = 1;
  r.Ts = 1e-3;
  r.createdAt = isoNow();
  return db.createRun(r);
}

Submission submissionOf(const std::string& student, long long userId, long long run, double points) {
  Submission s;
  s.exercise = "03-robustness";
  s.task = "tune";
  s.userId = userId;
  s.student = student;
  s.className = "ctl-101";
  s.runId = run;
  s.exerciseHash = "abc";
  s.grade = {{"points", points}};
  s.points = points;
  s.maxPoints = 7;
  s.passed = points == 7;
  return s;
}

TEST(SubmissionStore, AttemptsCountsLatestOverridesRegrade) {
  TempDb t;
  Database db(t.dir / "lab.db");
  const long long r1 = someRun(db), r2 = someRun(db);
  addAttempt(db, {r1, "03-robustness", "tune", "abc", ""});
  const auto a = attemptOf(db, r1);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->task, "tune");
  EXPECT_FALSE(a->createdAt.empty());
  EXPECT_FALSE(attemptOf(db, r2));

  const auto s1 = addSubmission(db, submissionOf("alice", 5, r1, 3));
  const auto s2 = addSubmission(db, submissionOf("alice", 5, r2, 7));
  const auto s3 = addSubmission(db, submissionOf("bob", 6, r1, 1));
  EXPECT_GT(s2.id, s1.id);
  EXPECT_EQ(countSubmissions(db, "03-robustness", "tune", 5, "alice"), 2);
  EXPECT_EQ(countSubmissions(db, "03-robustness", "tune", 6, "bob"), 1);
  EXPECT_EQ(countSubmissions(db, "03-robustness", "larger-error", 5, "alice"), 0);

  SubmissionFilter latest;
  latest.latestOnly = true;
  latest.className = "CTL-101";  // classes compare without case
  auto l = listSubmissions(db, latest);
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0].id, s3.id);  // newest first
  EXPECT_EQ(l[1].id, s2.id);  // alice's latest, not her first
  EXPECT_DOUBLE_EQ(l[1].points, 7);
  EXPECT_EQ(l[1].grade.at("points"), 7);

  SubmissionFilter mine;
  mine.userId = 5;
  EXPECT_EQ(listSubmissions(db, mine).size(), 2u);

  auto o = overrideSubmission(db, s3.id, 4.5, "partly right: the TV bound was met on joint 1", "carol");
  ASSERT_TRUE(o);
  EXPECT_DOUBLE_EQ(o->finalPoints(), 4.5);
  EXPECT_DOUBLE_EQ(o->points, 1);
  EXPECT_EQ(o->overrideBy, "carol");
  EXPECT_EQ(o->json().at("override").at("comment"), "partly right: the TV bound was met on joint 1");
  o = overrideSubmission(db, s3.id, std::nullopt, "", "carol");
  EXPECT_FALSE(o->overridePoints);
  EXPECT_DOUBLE_EQ(o->finalPoints(), 1);

  regradeSubmission(db, s1.id, {{"points", 5}}, 5, 8, false, true, "def");
  const auto g = getSubmission(db, s1.id);
  EXPECT_DOUBLE_EQ(g->points, 5);
  EXPECT_DOUBLE_EQ(g->maxPoints, 8);
  EXPECT_TRUE(g->pending);
  EXPECT_EQ(g->exerciseHash, "def");

  // Deleting the run keeps the submission (its grade is what was handed in).
  db.deleteRun(r1);
  EXPECT_FALSE(attemptOf(db, r1));
  EXPECT_EQ(getSubmission(db, s3.id)->runId, 0);
  EXPECT_FALSE(getSubmission(db, 999));
}

}  // namespace
}  // namespace rl::db
