// The exercises through labd over real sockets: the catalogue, an attempt
// started with the exercise's locks and ranges, submissions graded at once (the
// reference gains pass, the typical wrong ones fail), what cannot be submitted,
// the instructor's override, the preview and the grade table as CSV.
#include "../server/labd_client.hpp"

#include <gtest/gtest.h>

#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <thread>

namespace {

using namespace labd_test;

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/rl-exapi-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
};

Reply patch(unsigned short port, const std::string& target, const json& body) {
  return request(port, http::verb::patch, target, body.dump());
}

// Waits (generously) until the run has ended; returns its record.
json waitEnded(unsigned short port, long long id) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  for (;;) {
    const auto r = get(port, "/api/runs/" + std::to_string(id));
    const json j = r.j();
    if (r.status == 200 && j.value("status", "running") != "running") return j;
    if (std::chrono::steady_clock::now() > until) throw std::runtime_error("run did not end: " + r.body);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

long long startAttempt(unsigned short port, const std::string& task, const json& body) {
  const auto r = post(port, "/api/exercises/03-robustness/tasks/" + task + "/runs", body);
  EXPECT_EQ(r.status, 201) << r.body;
  const long long id = r.j().value("id", 0LL);
  waitEnded(port, id);
  return id;
}

class ExercisesApi : public ::testing::Test {
 protected:
  TempDir dir;
  Labd labd{dir.path / "lab.db", {"--exercises", ROBUSTLAB_SOURCE_DIR "/exercises"}};
  unsigned short port() const { return labd.port(); }
};

TEST_F(ExercisesApi, CatalogueAndExercise) {
  auto r = get(port(), "/api/exercises");
  ASSERT_EQ(r.status, 200) << r.body;
  const json list = r.j().at("exercises");
  ASSERT_EQ(list.size(), 7u);
  EXPECT_EQ(list[0].at("id"), "01-smc-chattering");
  EXPECT_EQ(list[2].at("id"), "03-robustness");
  EXPECT_EQ(list[2].at("tasks").size(), 2u);

  r = get(port(), "/api/exercises/03-robustness");
  ASSERT_EQ(r.status, 200) << r.body;
  const json e = r.j();
  EXPECT_NE(e.at("instructions").get<std::string>().find("$$"), std::string::npos);  // equations for KaTeX
  EXPECT_FALSE(e.at("tasks")[0].contains("reference"));                            // no solutions for students
  EXPECT_EQ(e.at("tasks")[0].at("you").at("submissions_left"), 5);
  bool c1Editable = false, lockedSeen = false;
  for (const auto& p : e.at("controllers_detail").at("ibsmc").at("params")) {
    if (p.at("name") == "c1") c1Editable = p.at("editable").get<bool>();
    if (!p.at("editable").get<bool>()) lockedSeen = true;
  }
  EXPECT_TRUE(c1Editable);
  EXPECT_TRUE(lockedSeen);

  r = get(port(), "/api/exercises/99-none");
  EXPECT_EQ(r.status, 404);
  EXPECT_NE(r.body.find("03-robustness"), std::string::npos) << "names the exercises there are: " << r.body;
  r = post(port(), "/api/exercises/03-robustness/tasks/nope/runs", json::object());
  EXPECT_EQ(r.status, 404);
  EXPECT_NE(r.body.find("larger-error"), std::string::npos) << r.body;
}

TEST_F(ExercisesApi, AttemptsEnforceTheExercise) {
  // A parameter the student may not set, one out of the exercise's range, a controller the task does not allow.
  auto r = post(port(), "/api/exercises/03-robustness/tasks/tune/runs", {{"controller", "ibsmc"}, {"params", {{"D", 1}}}});
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(r.body.find("locked"), std::string::npos) << r.body;
  r = post(port(), "/api/exercises/03-robustness/tasks/tune/runs", {{"controller", "ibsmc"}, {"params", {{"c1", 500}}}});
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(r.body.find("[0.5, 100]"), std::string::npos) << r.body;
  r = post(port(), "/api/exercises/03-robustness/tasks/tune/runs", {{"controller", "smc"}});
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(r.body.find("ibsmc, iadsc"), std::string::npos) << r.body;
  r = post(port(), "/api/exercises/03-robustness/tasks/tune/runs", {{"backend", "hardware"}});
  EXPECT_EQ(r.status, 400);

  // The run lasts the task's 2 s; a plain run (not an attempt) cannot be submitted.
  const long long id = startAttempt(port(), "tune", {{"controller", "ibsmc"}, {"params", {{"c1", 6}, {"c2", 6}, {"W", 60}}}});
  const json run = get(port(), "/api/runs/" + std::to_string(id)).j();
  EXPECT_DOUBLE_EQ(run.at("duration").get<double>(), 2.0);
  r = post(port(), "/api/runs", {{"scenario", "ch2-regulation"}, {"controller", "ibsmc"}, {"mode", "fast"}, {"duration", 2}});
  ASSERT_EQ(r.status, 201) << r.body;
  const long long plain = r.j().at("id");
  waitEnded(port(), plain);
  r = post(port(), "/api/exercises/03-robustness/tasks/tune/submissions", {{"run", plain}});
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(r.body.find("not an attempt"), std::string::npos) << r.body;
  // An attempt at one task is not one at another (its plant differs).
  r = post(port(), "/api/exercises/03-robustness/tasks/larger-error/submissions", {{"run", id}});
  EXPECT_EQ(r.status, 400);
  // Answers are checked.
  r = post(port(), "/api/exercises/03-robustness/tasks/tune/submissions", {{"run", id}, {"answers", {{"tradeoff", 7}}}});
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(r.body.find("tradeoff"), std::string::npos) << r.body;
  r = post(port(), "/api/exercises/03-robustness/tasks/tune/submissions", {{"answers", {{"tradeoff", 1}}}});
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(r.body.find("'run'"), std::string::npos) << r.body;
}

TEST_F(ExercisesApi, SubmitGradeOverrideAndExport) {
  // The reference gains pass every criterion.
  const long long good = startAttempt(port(), "tune", {{"controller", "ibsmc"}, {"params", {{"c1", 6}, {"c2", 6}, {"W", 60}}}});
  auto r = post(port(), "/api/exercises/03-robustness/tasks/tune/submissions", {{"run", good}, {"answers", {{"tradeoff", 1}}}});
  ASSERT_EQ(r.status, 201) << r.body;
  json s = r.j();
  EXPECT_TRUE(s.at("passed").get<bool>()) << s.dump(2);
  EXPECT_DOUBLE_EQ(s.at("points").get<double>(), 7);
  EXPECT_DOUBLE_EQ(s.at("max_points").get<double>(), 7);
  const json& crit = s.at("grade").at("criteria");
  ASSERT_EQ(crit.size(), 4u);
  EXPECT_EQ(crit[1].at("name"), "settling_time[all] ≤ 1");
  EXPECT_TRUE(crit[1].at("measured").is_number());
  EXPECT_LE(crit[1].at("measured").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(crit[1].at("bound_value").at("max").get<double>(), 1.0);
  EXPECT_FALSE(crit[1].at("feedback").get<std::string>().empty());
  EXPECT_FALSE(s.at("late").get<bool>());

  // The thesis's gains (2.33): fast, but their TV is far above 10³.
  const long long bad = startAttempt(port(), "tune", {{"controller", "ibsmc"}, {"params", {{"c1", 20}, {"c2", 30}, {"W", 100}}}});
  r = post(port(), "/api/exercises/03-robustness/tasks/tune/submissions", {{"run", bad}, {"answers", {{"tradeoff", 0}}}});
  ASSERT_EQ(r.status, 201) << r.body;
  s = r.j();
  EXPECT_FALSE(s.at("passed").get<bool>());
  const json& tv = s.at("grade").at("criteria")[2];
  EXPECT_EQ(tv.at("name"), "tv[all] ≤ 1000");
  EXPECT_FALSE(tv.at("passed").get<bool>());
  EXPECT_GT(tv.at("measured").get<double>(), 1e3);
  EXPECT_NE(tv.at("feedback").get<std::string>().find("lower W"), std::string::npos) << tv.dump();
  const long long badId = s.at("id");

  // The standing: two of five submissions used; the latest counts.
  const json e = get(port(), "/api/exercises/03-robustness").j();
  EXPECT_EQ(e.at("tasks")[0].at("you").at("submissions_left"), 3);
  EXPECT_EQ(e.at("tasks")[0].at("you").at("latest").at("id"), badId);

  // The instructor overrides the latest grade; an override needs a reason and stays within the points.
  r = patch(port(), "/api/submissions/" + std::to_string(badId), {{"points", 5}});
  EXPECT_EQ(r.status, 400);
  r = patch(port(), "/api/submissions/" + std::to_string(badId), {{"points", 8}, {"comment", "x"}});
  EXPECT_EQ(r.status, 400);
  r = patch(port(), "/api/submissions/" + std::to_string(badId), {{"points", 5}, {"comment", "TV measured on the old filter"}});
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_DOUBLE_EQ(r.j().at("final_points").get<double>(), 5);

  // The run reports say which exercise and task each run was for and carry its grade: the points that
  // count (the override's), every criterion with its points and what was measured, and the override's reason.
  r = get(port(), "/api/runs/" + std::to_string(bad) + "/report.html");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_NE(r.body.find("<th scope=\"row\">Exercise</th>"), std::string::npos);
  EXPECT_NE(r.body.find("(03-robustness)"), std::string::npos);
  EXPECT_NE(r.body.find("(tune)"), std::string::npos);
  EXPECT_NE(r.body.find("<h2>Grade</h2>"), std::string::npos);
  EXPECT_NE(r.body.find("<b>5</b> of 7 — not passed"), std::string::npos) << r.body.substr(r.body.find("<h2>Grade</h2>"), 600);
  EXPECT_NE(r.body.find("tv[all] ≤ 1000"), std::string::npos);
  EXPECT_NE(r.body.find("TV measured on the old filter"), std::string::npos);
  EXPECT_NE(r.body.find("the grader gave "), std::string::npos);
  r = get(port(), "/api/runs/" + std::to_string(good) + "/report.html");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_NE(r.body.find("<b>7</b> of 7 — passed"), std::string::npos);
  EXPECT_EQ(r.body.find("the grader gave "), std::string::npos);
  // A run that was not handed in has no grade.
  const long long unsubmitted = startAttempt(port(), "tune", {{"controller", "ibsmc"}, {"params", {{"c1", 6}, {"c2", 6}, {"W", 60}}}});
  r = get(port(), "/api/runs/" + std::to_string(unsubmitted) + "/report.html");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_NE(r.body.find("(03-robustness)"), std::string::npos);
  EXPECT_EQ(r.body.find("<h2>Grade</h2>"), std::string::npos);

  // The class table and its CSV: one row per student, one column per task, the override's points.
  r = get(port(), "/api/classes/-/grades");
  ASSERT_EQ(r.status, 200) << r.body;
  const json table = r.j();
  ASSERT_EQ(table.at("students").size(), 1u);
  const json cell = table.at("students")[0].at("cells").at("03-robustness/tune");
  EXPECT_DOUBLE_EQ(cell.at("points").get<double>(), 5);
  EXPECT_TRUE(cell.at("overridden").get<bool>());
  EXPECT_EQ(cell.at("run"), bad);
  r = get(port(), "/api/classes/-/grades.csv");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.contentType.rfind("text/csv", 0), 0u);
  const auto firstLine = r.body.substr(0, r.body.find("\r\n"));
  EXPECT_EQ(firstLine.rfind("username,display_name,class,01-smc-chattering ", 0), 0u) << firstLine;
  EXPECT_NE(firstLine.find(",03-robustness tune (7),03-robustness larger-error (6),"), std::string::npos) << firstLine;
  const auto second = r.body.substr(r.body.find("\r\n") + 2);
  EXPECT_EQ(second.rfind("local,", 0), 0u) << second;
  EXPECT_NE(second.find(",5,"), std::string::npos) << second;
}

TEST_F(ExercisesApi, PreviewRunsTheReferenceSolutions) {
  const auto r = get(port(), "/api/exercises/03-robustness/preview");
  ASSERT_EQ(r.status, 200) << r.body;
  const json p = r.j();
  EXPECT_TRUE(p.at("ok").get<bool>()) << p.dump(2);
  ASSERT_EQ(p.at("tasks").size(), 2u);
  EXPECT_TRUE(p.at("tasks")[0].at("reference").at("grade").at("passed").get<bool>());
  EXPECT_FALSE(p.at("tasks")[0].at("wrong").at("grade").at("passed").get<bool>());
}

}  // namespace
