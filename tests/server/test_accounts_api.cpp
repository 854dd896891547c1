// Accounts end to end over real sockets: the single-user mode and the safe
// default beyond loopback, sign-in and the cookie's flags, sessions that
// survive a restart and end at sign-out, the sign-in rate limit, API tokens,
// users managed over the API, and the audit log (filters, CSV, kill -9).
#include "auth_client.hpp"

#include "robustlab/db/audit.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>

using namespace labd_test;
using rl::db::Role;

namespace {

// Runs labd to completion (for start-up refusals): exit code and stderr.
std::pair<int, std::string> runLabd(std::vector<std::string> args) {
  int err[2];
  if (pipe(err) != 0) throw std::runtime_error("pipe");
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(err[1], STDERR_FILENO);
    const int devnull = open("/dev/null", O_WRONLY);
    dup2(devnull, STDOUT_FILENO);
    close(err[0]);
    close(err[1]);
    args.insert(args.begin(), LABD_PATH);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(LABD_PATH, argv.data());
    _exit(127);
  }
  close(err[1]);
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = read(err[0], buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
  close(err[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

const json kFastRun = {{"scenario", "ch2-regulation"}, {"mode", "fast"}, {"duration", 0.2}};

TEST(SingleUser, NoAccountsOnLoopbackAllowsEverythingAndSaysSo) {
  Labd labd(tempDb("single"));
  auto me = send(labd.port(), "GET", "/api/me");
  ASSERT_EQ(me.status, 200) << me.body;
  EXPECT_EQ(me.j()["mode"], "single-user");
  EXPECT_TRUE(me.j()["user"].is_null());
  EXPECT_NE(me.j()["notice"].get<std::string>().find("single-user"), std::string::npos);
  EXPECT_EQ(me.j()["permissions"]["delete_run"]["allowed"], true);
  EXPECT_EQ(send(labd.port(), "POST", "/api/runs", {}, kFastRun.dump()).status, 201);
  EXPECT_EQ(send(labd.port(), "POST", "/api/login", {}, json{{"user", "x"}, {"password", "y-password"}}.dump()).status, 401);
  // Relayed by a proxy: not the local user, so nothing but the public routes.
  auto proxied = send(labd.port(), "POST", "/api/runs", {}, kFastRun.dump(), {{"x-forwarded-for", "203.0.113.9"}});
  EXPECT_EQ(proxied.status, 401) << proxied.body;
  EXPECT_EQ(send(labd.port(), "GET", "/api/health", {}, "", {{"x-forwarded-for", "203.0.113.9"}}).status, 200);
}

TEST(SafeDefaults, BeyondLoopbackLabdRefusesToStartWithoutAnAdmin) {
  const auto db = tempDb("bind-any");
  auto [code, err] = runLabd({"--port", "0", "--db", db.string(), "--bind", "0.0.0.0"});
  EXPECT_EQ(code, 2) << err;
  EXPECT_NE(err.find("no admin account"), std::string::npos) << err;
  EXPECT_NE(err.find("labctl users add"), std::string::npos) << err;
  // A student alone is not enough.
  makeUsers(db, {{"stu", Role::student, ""}});
  auto [code2, err2] = runLabd({"--port", "0", "--db", db.string(), "--bind", "::"});
  EXPECT_EQ(code2, 2) << err2;
}

TEST(SafeDefaults, WithAnAdminBeyondLoopbackNothingRunsWithoutSignIn) {
  const auto db = tempDb("bind-any-admin");
  // --init-admin with the password from the environment.
  setenv("ROBUSTLAB_ADMIN_PASSWORD", "first-admin-pw", 1);
  Labd labd(db, {"--bind", "127.0.0.1", "--init-admin", "boss"});
  unsetenv("ROBUSTLAB_ADMIN_PASSWORD");
  EXPECT_EQ(send(labd.port(), "GET", "/api/me").j()["mode"], "accounts");
  EXPECT_EQ(send(labd.port(), "GET", "/api/health").status, 200) << "health stays public";
  for (auto [m, path] : {std::pair{"POST", "/api/runs"}, {"GET", "/api/runs"}, {"GET", "/api/scenarios"},
                         {"GET", "/api/hardware"}, {"POST", "/api/hardware/estop"}, {"GET", "/api/users"}}) {
    auto r = send(labd.port(), m, path, {}, std::string(m) == "POST" ? kFastRun.dump() : "");
    EXPECT_EQ(r.status, 401) << m << " " << path << ": " << r.body;
    EXPECT_EQ(r.error(), "unauthorized");
  }
  EXPECT_FALSE(signIn(labd.port(), "boss", "first-admin-pw").empty());
}

TEST(SafeDefaults, InitAdminPrintsAOneTimePassword) {
  const auto db = tempDb("init-admin-printed");
  int out[2];
  ASSERT_EQ(pipe(out), 0);
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], STDOUT_FILENO);
    close(out[0]);
    close(out[1]);
    unsetenv("ROBUSTLAB_ADMIN_PASSWORD");
    execl(LABD_PATH, LABD_PATH, "--port", "0", "--db", db.c_str(), "--init-admin", "chief", nullptr);
    _exit(127);
  }
  close(out[1]);
  FILE* f = fdopen(out[0], "r");
  std::string password;
  unsigned short port = 0;
  char line[512];
  while (std::fgets(line, sizeof line, f)) {
    const std::string s(line);
    if (auto p = s.find("one-time password: "); p != std::string::npos) password = s.substr(p + 19, 16);
    if (auto p = s.find("http://127.0.0.1:"); p != std::string::npos) {
      port = static_cast<unsigned short>(std::stoi(s.substr(p + 17)));
      break;
    }
  }
  ASSERT_EQ(password.size(), 16u);
  ASSERT_NE(port, 0);
  EXPECT_FALSE(signIn(port, "chief", password).empty());
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  fclose(f);
}

class Signed : public ::testing::Test {
 protected:
  void SetUp() override {
    db = tempDb(::testing::UnitTest::GetInstance()->current_test_info()->name());
    makeUsers(db, {{"root", Role::admin, ""}, {"alice", Role::student, "c1"}, {"teach", Role::instructor, "c1"},
                   {"carol", Role::student, "c2"}});
    labd = std::make_unique<Labd>(db);
  }
  unsigned short port() const { return labd->port(); }
  std::filesystem::path db;
  std::unique_ptr<Labd> labd;
};

TEST_F(Signed, TheCookieIsHttpOnlyStrictAndTheSessionEndsAtSignOut) {
  AuthReply r;
  const std::string cookie = signIn(port(), "alice", "password-123", &r);
  ASSERT_FALSE(cookie.empty()) << r.body;
  ASSERT_EQ(r.setCookies.size(), 1u);
  const std::string& set = r.setCookies[0];
  EXPECT_NE(set.find("HttpOnly"), std::string::npos) << set;
  EXPECT_NE(set.find("SameSite=Strict"), std::string::npos) << set;
  EXPECT_NE(set.find("Path=/"), std::string::npos) << set;
  EXPECT_EQ(set.find("Secure"), std::string::npos) << "no Secure over plain HTTP: " << set;
  EXPECT_EQ(r.j()["user"]["name"], "alice");
  EXPECT_EQ(cookie.size(), std::string("rl_session=").size() + 43) << "256 random bits";
  auto me = send(port(), "GET", "/api/me", {cookie});
  EXPECT_EQ(me.j()["user"]["role"], "student");
  EXPECT_EQ(me.j()["via"], "session");
  EXPECT_EQ(me.j()["permissions"]["manage_users"]["allowed"], false);
  EXPECT_FALSE(me.j()["permissions"]["manage_users"]["reason"].get<std::string>().empty());
  // Wrong password, unknown user: the same answer.
  AuthReply bad1, bad2;
  signIn(port(), "alice", "wrong-password", &bad1);
  signIn(port(), "nobody", "wrong-password", &bad2);
  EXPECT_EQ(bad1.status, 401);
  EXPECT_EQ(bad1.body, bad2.body);
  // Sign out: the cookie is cleared and the session is gone server-side.
  auto out = send(port(), "POST", "/api/logout", {cookie});
  EXPECT_EQ(out.status, 204);
  ASSERT_EQ(out.setCookies.size(), 1u);
  EXPECT_NE(out.setCookies[0].find("Max-Age=0"), std::string::npos);
  auto after = send(port(), "GET", "/api/runs", {cookie});
  EXPECT_EQ(after.status, 401);
  EXPECT_NE(after.body.find("session has ended"), std::string::npos) << after.body;
}

TEST_F(Signed, SessionsSurviveARestart) {
  const std::string cookie = signIn(port(), "alice", "password-123");
  ASSERT_FALSE(cookie.empty());
  EXPECT_EQ(send(port(), "POST", "/api/runs", {cookie}, kFastRun.dump()).status, 201);
  EXPECT_EQ(labd->terminate(), 0);
  labd = std::make_unique<Labd>(db);
  auto me = send(port(), "GET", "/api/me", {cookie});
  EXPECT_EQ(me.j()["user"]["name"], "alice") << me.body;
  auto runs = send(port(), "GET", "/api/runs", {cookie}).j();
  ASSERT_EQ(runs["runs"].size(), 1u);
  EXPECT_EQ(runs["runs"][0]["owner"], "alice");
}

TEST_F(Signed, FailedSignInsAreLimitedPerUser) {
  for (int i = 0; i < 5; ++i) {
    AuthReply r;
    signIn(port(), "alice", "wrong-password-" + std::to_string(i), &r);
    EXPECT_EQ(r.status, 401) << i;
  }
  AuthReply limited;
  signIn(port(), "alice", "password-123", &limited);
  EXPECT_EQ(limited.status, 429) << "even the right password waits: " << limited.body;
  EXPECT_EQ(limited.error(), "too_many_requests");
  EXPECT_GT(std::stoi(limited.headers["retry-after"]), 0);
  // Another user from the same address is not locked out (the address limit is higher).
  EXPECT_FALSE(signIn(port(), "carol", "password-123").empty());
  // Audited: the failures and the refusal.
  const std::string admin = signIn(port(), "root", "password-123");
  auto rows = send(port(), "GET", "/api/audit?user=alice&limit=50", {admin}).j()["rows"];
  int failed = 0, refusedRows = 0;
  for (const auto& row : rows) {
    failed += row["action"] == "login_failed";
    refusedRows += row["action"] == "login_refused";
  }
  EXPECT_EQ(failed, 5);
  EXPECT_EQ(refusedRows, 1);
}

TEST_F(Signed, ApiTokensWorkAsBearerAreListedAndRevocable) {
  const std::string cookie = signIn(port(), "alice", "password-123");
  auto made = send(port(), "POST", "/api/tokens", {cookie}, json{{"name", "my script"}}.dump());
  ASSERT_EQ(made.status, 201) << made.body;
  const std::string secret = made.j()["token"];
  EXPECT_EQ(secret.rfind("rlt_", 0), 0u);
  const Creds bearer{"", secret};
  auto me = send(port(), "GET", "/api/me", bearer).j();
  EXPECT_EQ(me["user"]["name"], "alice");
  EXPECT_EQ(me["via"], "token");
  EXPECT_EQ(send(port(), "POST", "/api/runs", bearer, kFastRun.dump()).status, 201);
  auto list = send(port(), "GET", "/api/tokens", {cookie}).j()["tokens"];
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0]["name"], "my script");
  EXPECT_FALSE(list[0].contains("token")) << "the secret is shown once";
  EXPECT_FALSE(list[0]["last_used_at"].is_null());
  // Another user cannot revoke it; alice can.
  const std::string carol = signIn(port(), "carol", "password-123");
  const std::string id = std::to_string(made.j()["id"].get<long long>());
  EXPECT_EQ(send(port(), "DELETE", "/api/tokens/" + id, {carol}).status, 403);
  EXPECT_EQ(send(port(), "DELETE", "/api/tokens/" + id, {cookie}).status, 204);
  auto after = send(port(), "GET", "/api/runs", bearer);
  EXPECT_EQ(after.status, 401);
  EXPECT_NE(after.body.find("token is not valid"), std::string::npos) << after.body;
  EXPECT_EQ(send(port(), "GET", "/api/runs", {"", "rlt_garbage"}).status, 401);
  EXPECT_EQ(send(port(), "GET", "/api/runs", {}, "", {{"authorization", "Basic YWxpY2U6eA=="}}).status, 401);
}

TEST_F(Signed, UsersOverTheApiAndTheInstructorsReach) {
  const std::string admin = signIn(port(), "root", "password-123");
  const std::string teach = signIn(port(), "teach", "password-123");
  auto made = send(port(), "POST", "/api/users", {teach}, json{{"name", "dave"}, {"role", "student"}, {"class", "c1"}}.dump());
  ASSERT_EQ(made.status, 201) << made.body;
  const std::string pw = made.j()["password"];
  EXPECT_EQ(pw.size(), 16u);
  EXPECT_FALSE(signIn(port(), "dave", pw).empty());
  EXPECT_EQ(send(port(), "POST", "/api/users", {teach}, json{{"name", "eve"}, {"role", "admin"}, {"class", "c1"}}.dump()).status, 403)
      << "an instructor cannot make admins";
  EXPECT_EQ(send(port(), "POST", "/api/users", {teach}, json{{"name", "eve"}, {"role", "student"}, {"class", "c2"}}.dump()).status, 403)
      << "nor students of another class";
  EXPECT_EQ(send(port(), "DELETE", "/api/users/carol", {teach}).status, 403);
  auto mine = send(port(), "GET", "/api/users", {teach}).j()["users"];
  for (const auto& u : mine) EXPECT_EQ(u["class"], "c1") << u.dump();
  EXPECT_EQ(send(port(), "GET", "/api/users", {admin}).j()["users"].size(), 5u);
  EXPECT_EQ(send(port(), "PATCH", "/api/users/root", {admin}, json{{"role", "student"}}.dump()).status, 409)
      << "the last admin stays";
  auto bad = send(port(), "POST", "/api/users", {admin}, json{{"name", "x y"}, {"role", "student"}}.dump());
  EXPECT_EQ(bad.status, 400);
  EXPECT_NE(bad.body.find("letters, digits"), std::string::npos) << bad.body;
  EXPECT_EQ(send(port(), "POST", "/api/users", {admin}, json{{"name", "z"}, {"role", "boss"}}.dump()).status, 400);
  // A new password (set by the admin) ends dave's sessions.
  const std::string daveCookie = signIn(port(), "dave", pw);
  EXPECT_EQ(send(port(), "POST", "/api/users/dave/password", {admin}, json{{"password", "fresh-password"}}.dump()).status, 200);
  EXPECT_EQ(send(port(), "GET", "/api/runs", {daveCookie}).status, 401);
  EXPECT_FALSE(signIn(port(), "dave", "fresh-password").empty());
  // Own password change.
  const std::string alice = signIn(port(), "alice", "password-123");
  EXPECT_EQ(send(port(), "POST", "/api/me/password", {alice}, json{{"old", "nope-nope"}, {"new", "alice-new-pw"}}.dump()).status, 403);
  auto changed = send(port(), "POST", "/api/me/password", {alice}, json{{"old", "password-123"}, {"new", "alice-new-pw"}}.dump());
  EXPECT_EQ(changed.status, 204) << changed.body;
  EXPECT_FALSE(signIn(port(), "alice", "alice-new-pw").empty());
  // Removed: the user's sessions end; their runs stay with their name.
  const std::string carol = signIn(port(), "carol", "password-123");
  auto run = send(port(), "POST", "/api/runs", {carol}, kFastRun.dump()).j()["id"].get<long long>();
  EXPECT_EQ(send(port(), "DELETE", "/api/users/carol", {admin}).status, 204);
  EXPECT_EQ(send(port(), "GET", "/api/me", {carol}).j()["user"].is_null(), true);
  EXPECT_EQ(send(port(), "GET", "/api/runs/" + std::to_string(run), {admin}).j()["owner"], "carol");
}

TEST_F(Signed, AuditLogRecordsWhoWhenWhereWhatAndSurvivesKillNine) {
  const std::string alice = signIn(port(), "alice", "password-123");
  const std::string carol = signIn(port(), "carol", "password-123");
  signIn(port(), "alice", "not-her-password");
  const long long run = send(port(), "POST", "/api/runs", {alice},
                             json{{"scenario", "ch2-regulation"}, {"duration", 30}}.dump()).j()["id"];
  EXPECT_EQ(send(port(), "PATCH", "/api/runs/" + std::to_string(run) + "/params", {alice}, json{{"k", 7}}.dump()).status, 200);
  EXPECT_EQ(send(port(), "POST", "/api/runs/" + std::to_string(run) + "/stop", {alice}).status, 200);
  EXPECT_EQ(send(port(), "DELETE", "/api/runs/" + std::to_string(run), {alice}).status, 204);
  send(port(), "POST", "/api/runs", {carol}, kFastRun.dump());
  // Killed at once: every row was committed before its answer.
  labd->kill9();
  {
    rl::db::Database d(db);
    auto rows = rl::db::AuditLog(d).list({});
    std::map<std::string, int> count;
    for (const auto& r : rows) ++count[r.action];
    EXPECT_EQ(count["login"], 2);
    EXPECT_EQ(count["login_failed"], 1);
    EXPECT_EQ(count["run_start"], 2);
    EXPECT_EQ(count["gain_change"], 1);
    EXPECT_EQ(count["run_stop"], 1);
    EXPECT_EQ(count["run_delete"], 1);
    for (const auto& r : rows) {
      EXPECT_FALSE(r.at.empty());
      EXPECT_EQ(r.remote, "127.0.0.1") << r.action;
    }
    for (const auto& r : rows)
      if (r.action == "gain_change") {
        EXPECT_EQ(r.user, "alice");
        EXPECT_EQ(r.target, "run " + std::to_string(run));
        EXPECT_EQ(r.detail["applied"]["k"][0], 7);
      }
  }
  labd = std::make_unique<Labd>(db);
  const std::string admin = signIn(port(), "root", "password-123");
  const std::string teach = signIn(port(), "teach", "password-123");
  auto all = send(port(), "GET", "/api/audit?limit=1000", {admin}).j();
  auto forTeach = send(port(), "GET", "/api/audit?limit=1000", {teach}).j();
  EXPECT_GT(all["total"].get<long long>(), forTeach["total"].get<long long>());
  for (const auto& r : forTeach["rows"]) EXPECT_EQ(r["class"], "c1") << r.dump();
  EXPECT_EQ(send(port(), "GET", "/api/audit?class=c2", {teach}).status, 403);
  EXPECT_EQ(send(port(), "GET", "/api/audit", {signIn(port(), "alice", "password-123")}).status, 403);
  auto csv = send(port(), "GET", "/api/audit.csv?action=run_start", {admin});
  ASSERT_EQ(csv.status, 200);
  EXPECT_EQ(csv.headers["content-type"], "text/csv; charset=utf-8");
  EXPECT_EQ(csv.body.rfind("id,at,user,class,remote,action,target,ok,detail\r\n", 0), 0u) << csv.body.substr(0, 200);
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), 3) << csv.body;
  EXPECT_EQ(send(port(), "GET", "/api/audit?from=yesterday", {admin}).status, 400);
}

}  // namespace
