// The exercises with accounts (issue 11's users, classes and permission table):
// a student's attempt is theirs and only they can submit it; a student of
// another class cannot; the instructor sees their class's grade table (every
// student of the class, submitted or not) and overrides; observers and
// students get no grade table; an instructor cannot read another class's.
#include "../server/auth_client.hpp"
#include "../server/labd_client.hpp"

#include <gtest/gtest.h>

#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <thread>

namespace {

using namespace labd_test;
using rl::db::Role;

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/rl-exacc-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
};

class ExercisesAccounts : public ::testing::Test {
 protected:
  void SetUp() override {
    makeUsers(dir.path / "lab.db", {{"alice", Role::student, "ctl-a"},
                                    {"dora", Role::student, "ctl-a"},
                                    {"bob", Role::student, "ctl-b"},
                                    {"carol", Role::instructor, "ctl-a"},
                                    {"olga", Role::observer, "ctl-a"}});
    labd = std::make_unique<Labd>(dir.path / "lab.db", std::vector<std::string>{"--exercises", ROBUSTLAB_SOURCE_DIR "/exercises"});
    for (const char* u : {"alice", "bob", "carol", "olga"}) {
      creds[u].cookie = signIn(labd->port(), u, "password-123");
      ASSERT_FALSE(creds[u].cookie.empty()) << u;
    }
  }
  AuthReply call(const std::string& who, const std::string& method, const std::string& target, const json& body = nullptr) {
    return send(labd->port(), method, target, creds[who], body.is_null() ? "" : body.dump());
  }
  long long attempt(const std::string& who, const json& params) {
    auto r = call(who, "POST", "/api/exercises/03-robustness/tasks/tune/runs", {{"controller", "ibsmc"}, {"params", params}});
    EXPECT_EQ(r.status, 201) << r.body;
    const long long id = r.j().value("id", 0LL);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (call(who, "GET", "/api/runs/" + std::to_string(id)).j().value("status", "running") == "running") {
      if (std::chrono::steady_clock::now() > until) ADD_FAILURE() << "run " << id << " did not end";
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return id;
  }

  TempDir dir;
  std::unique_ptr<Labd> labd;
  std::map<std::string, Creds> creds;
};

TEST_F(ExercisesAccounts, StudentsSubmitTheirOwnInstructorsGradeTheirClass) {
  // Signed out: nothing.
  EXPECT_EQ(send(labd->port(), "GET", "/api/exercises").status, 401);
  // Observers read the exercises but start and submit nothing.
  EXPECT_EQ(call("olga", "GET", "/api/exercises/03-robustness").status, 200);
  EXPECT_EQ(call("olga", "POST", "/api/exercises/03-robustness/tasks/tune/runs", json::object()).status, 403);

  const long long run = attempt("alice", {{"c1", 6}, {"c2", 6}, {"W", 60}});
  const json rec = call("alice", "GET", "/api/runs/" + std::to_string(run)).j();
  EXPECT_EQ(rec.value("owner", ""), "alice") << rec.dump();

  // Bob (another class) cannot submit Alice's run.
  auto r = call("bob", "POST", "/api/exercises/03-robustness/tasks/tune/submissions", {{"run", run}});
  EXPECT_TRUE(r.status == 403 || r.status == 404) << r.status << " " << r.body;
  // Alice can.
  r = call("alice", "POST", "/api/exercises/03-robustness/tasks/tune/submissions", {{"run", run}, {"answers", {{"tradeoff", 1}}}});
  ASSERT_EQ(r.status, 201) << r.body;
  const json sub = r.j();
  EXPECT_EQ(sub.at("student"), "alice");
  EXPECT_EQ(sub.at("class"), "ctl-a");
  EXPECT_TRUE(sub.at("passed").get<bool>());
  const long long sid = sub.at("id");

  // The run's report carries the grade for Alice and for her class's instructor; Bob cannot read it.
  const std::string report = "/api/runs/" + std::to_string(run) + "/report.html";
  for (const char* who : {"alice", "carol"}) {
    const auto rep = call(who, "GET", report);
    ASSERT_EQ(rep.status, 200) << who << " " << rep.body;
    EXPECT_NE(rep.body.find("<h2>Grade</h2>"), std::string::npos) << who;
    EXPECT_NE(rep.body.find("of 7 — passed"), std::string::npos) << who;
  }
  const int bobStatus = call("bob", "GET", report).status;
  EXPECT_TRUE(bobStatus == 403 || bobStatus == 404) << bobStatus;

  // Bob sees his own standing only, not Alice's submission.
  EXPECT_EQ(call("bob", "GET", "/api/submissions/" + std::to_string(sid)).status, 404);
  auto mine = call("bob", "GET", "/api/exercises/03-robustness/submissions").j();
  EXPECT_TRUE(mine.at("submissions").empty());
  EXPECT_EQ(call("alice", "GET", "/api/exercises/03-robustness").j().at("tasks")[0].at("you").at("submissions_left"), 4);

  // Students and observers get no grade table; Carol gets her class's, with every student of it.
  EXPECT_EQ(call("alice", "GET", "/api/classes/ctl-a/grades").status, 403);
  EXPECT_EQ(call("olga", "GET", "/api/classes/ctl-a/grades.csv").status, 403);
  EXPECT_EQ(call("carol", "GET", "/api/classes/ctl-b/grades").status, 403);
  EXPECT_EQ(call("carol", "GET", "/api/classes/-/grades").status, 403);  // every class: admins only
  r = call("carol", "GET", "/api/classes/ctl-a/grades");
  ASSERT_EQ(r.status, 200) << r.body;
  const json table = r.j();
  ASSERT_EQ(table.at("students").size(), 2u);  // alice and dora (no submission yet)
  EXPECT_EQ(table.at("students")[0].at("name"), "alice");
  EXPECT_DOUBLE_EQ(table.at("students")[0].at("cells").at("03-robustness/tune").at("points").get<double>(), 7);
  EXPECT_EQ(table.at("students")[1].at("name"), "dora");
  EXPECT_TRUE(table.at("students")[1].at("cells").empty());
  r = call("carol", "GET", "/api/classes/ctl-a/grades.csv");
  ASSERT_EQ(r.status, 200);
  EXPECT_NE(r.body.find("\r\nalice,"), std::string::npos) << r.body;
  EXPECT_NE(r.body.find("\r\ndora,"), std::string::npos) << r.body;

  // Overrides: Carol on her class's submission; not Alice; the preview only for instructors.
  EXPECT_EQ(call("alice", "PATCH", "/api/submissions/" + std::to_string(sid), {{"points", 7}, {"comment", "mine"}}).status, 403);
  r = call("carol", "PATCH", "/api/submissions/" + std::to_string(sid), {{"points", 6}, {"comment", "the written answer is missing"}});
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.j().at("override").at("by"), "carol");
  EXPECT_DOUBLE_EQ(call("alice", "GET", "/api/submissions/" + std::to_string(sid)).j().at("final_points").get<double>(), 6);
  EXPECT_EQ(call("alice", "GET", "/api/exercises/03-robustness/preview").status, 403);
}

}  // namespace
