// Regression tests of issue 18 (labd hardening), against a real labd
// subprocess: a failed store, a full or deleted database, a second instance,
// kill -9, slow readers, the bound address.
#include "labd_client.hpp"
#include "labd_hardening.hpp"

#include "robustlab/db/database.hpp"

#include "../../server/src/sessions.hpp"

#include <sqlite3.h>

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <iterator>
#include <sstream>

using namespace labd_test;

namespace {

// Runs labd with `args` (no --port/--db added), returns its exit code and
// everything it printed (stdout and stderr), or -1 when it was still running
// after `seconds` (then killed).
std::pair<int, std::string> runLabd(const std::vector<std::string>& args, double seconds) {
  int out[2];
  if (pipe(out) != 0) return {-2, ""};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], STDOUT_FILENO);
    dup2(out[1], STDERR_FILENO);
    close(out[0]);
    close(out[1]);
    std::vector<std::string> all = {Labd::labdPath()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(all[0].c_str(), argv.data());
    _exit(127);
  }
  close(out[1]);
  fcntl(out[0], F_SETFL, O_NONBLOCK);
  std::string text;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  bool exited = false;
  while (std::chrono::steady_clock::now() < deadline) {
    char buf[4096];
    const auto n = read(out[0], buf, sizeof buf);
    if (n > 0) text.append(buf, static_cast<std::size_t>(n));
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!exited) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
  char buf[4096];
  for (ssize_t n; (n = read(out[0], buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(n));
  close(out[0]);
  if (!exited) return {-1, text};
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), text};
}

}  // namespace

// Disk full: the store failed, yet the run said "completed" to its clients and
// stayed "running, stored" for ever; its samples were lost.
TEST(LabdStorage, AFailedStoreEndsTheRunFailedAndKeepsItsSamples) {
  const auto db = tempDb("diskfull");
  // Files labd writes may not pass 4 MB (as a full disk would refuse them).
  Labd d(db, {}, [] {
    signal(SIGXFSZ, SIG_IGN);
    rlimit rl{4u << 20, 4u << 20};
    setrlimit(RLIMIT_FSIZE, &rl);
  });
  const auto p = d.port();
  const long long id = startRun(p, {{"mode", "fast"}, {"duration", 100}, {"scenario", "ch2-yang-tracking"}});
  ASSERT_GT(id, 0);
  WsClient ws(p, "/ws/runs/" + std::to_string(id));
  const auto frames = ws.all(std::chrono::seconds(120));
  ASSERT_FALSE(frames.empty());
  json status;
  for (const auto& f : frames)
    if (f.value("type", "") == "status") status = f;
  EXPECT_EQ(status.value("status", ""), "failed") << status.dump();
  EXPECT_NE(status.value("cause", "").find("storing it failed"), std::string::npos) << status.dump();
  const json run = get(p, "/api/runs/" + std::to_string(id)).j();
  EXPECT_EQ(run["status"], "failed");
  EXPECT_FALSE(run["stored"].get<bool>());
  // The samples are still there: the series and the CSV come from memory.
  const auto expected = run["samples"].get<long long>();
  EXPECT_EQ(expected, 200001);
  EXPECT_EQ(get(p, "/api/runs/" + std::to_string(id) + "/series?channels=t&max_points=10").j().value("total", 0LL), expected);
  const auto csv = get(p, "/api/runs/" + std::to_string(id) + "/export.csv");
  EXPECT_EQ(csv.status, 200);
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), expected + 1);
  // A retry on a disk that is still full fails again, clearly.
  auto retry = post(p, "/api/runs/" + std::to_string(id) + "/store", json::object());
  for (int i = 0; i < 100 && retry.status == 202; ++i) {  // a loaded machine: the outcome came later
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    retry = post(p, "/api/runs/" + std::to_string(id) + "/store", json::object());
  }
  EXPECT_EQ(retry.status, 503) << retry.body;
  EXPECT_EQ(retry.j().value("error", ""), "storage_error") << retry.body;
  EXPECT_NE(retry.j().value("detail", "").find("failed again"), std::string::npos) << retry.body;
  EXPECT_FALSE(get(p, "/api/runs/" + std::to_string(id)).j()["stored"].get<bool>());
  EXPECT_EQ(get(p, "/api/health").status, 200);
  ASSERT_TRUE(d.alive());
}

TEST(LabdStorage, LowDiskRefusesNewRunsAndHealthSaysSo) {
  Labd d(tempDb("lowdisk"), {"--min-free-disk", "1000000000"});
  const auto p = d.port();
  const json h = get(p, "/api/health").j();
  EXPECT_EQ(h["status"], "degraded");
  EXPECT_FALSE(h["disk"]["ok"].get<bool>());
  EXPECT_TRUE(h["disk"]["free_bytes"].is_number());
  const auto r = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"mode", "fast"}});
  EXPECT_EQ(r.status, 503);
  EXPECT_EQ(r.j().value("error", ""), "storage_error");
  EXPECT_NE(r.j().value("detail", "").find("MiB free"), std::string::npos) << r.body;
}

// Item 10: deleting the database file went unnoticed.
TEST(LabdStorage, ADeletedDatabaseIsReported) {
  const auto db = tempDb("deleted");
  Labd d(db);
  const auto p = d.port();
  EXPECT_EQ(get(p, "/api/health").j()["status"], "ok");
  std::filesystem::remove(db);
  const json h = get(p, "/api/health").j();
  EXPECT_EQ(h["status"], "degraded");
  EXPECT_FALSE(h["database"]["ok"].get<bool>());
  ASSERT_FALSE(h["problems"].empty());
  EXPECT_NE(h["problems"][0].get<std::string>().find("deleted"), std::string::npos) << h.dump();
  const auto r = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"mode", "fast"}});
  EXPECT_EQ(r.status, 503) << r.body;
  EXPECT_EQ(r.j().value("error", ""), "storage_error");
}

// Item 9: a second labd on the same database started and marked the first
// one's live run aborted.
TEST(LabdStorage, ASecondLabdOnTheSameDatabaseExits) {
  const auto db = tempDb("twice");
  Labd first(db);
  const long long id = startRun(first.port(), {{"duration", 3}});
  const auto [code, text] = runLabd({"--port", "0", "--db", db.string()}, 20);
  EXPECT_NE(code, 0) << text;
  EXPECT_NE(code, -1) << "the second labd kept running: " << text;
  EXPECT_NE(text.find("already used by labd pid " + std::to_string(first.pid())), std::string::npos) << text;
  const json run = waitEnded(first.port(), id);
  EXPECT_EQ(run["status"], "completed");
  EXPECT_EQ(run["samples"], 6001);
}

// Item 12: kill -9 lost the run in progress (0 rows, aborted).
TEST(LabdStorage, KillNineKeepsAllButTheLastSecondOfTheRunningRun) {
  const auto db = tempDb("kill9flush");
  long long id = 0;
  {
    Labd d(db);
    id = startRun(d.port(), {{"duration", 60}});
    std::this_thread::sleep_for(std::chrono::milliseconds(4000));
    d.kill9();
  }
  {
    rl::db::Database check(db);
    EXPECT_EQ(check.integrityCheck(), "ok");
  }
  Labd d(db);
  const json run = get(d.port(), "/api/runs/" + std::to_string(id)).j();
  EXPECT_EQ(run["status"], "interrupted");
  // 4 s at 2 kHz, less the last flush interval and a loaded machine's slack.
  EXPECT_GE(run["samples"].get<long long>(), 2000) << run.dump();
  const json s = get(d.port(), "/api/runs/" + std::to_string(id) + "/series?channels=t&max_points=100000").j();
  EXPECT_EQ(s.value("total", 0LL), run["samples"].get<long long>());
  EXPECT_EQ(get(d.port(), "/api/runs?status=interrupted").j().value("total", 0), 1);
}

// ---------------------------------------------------------------------------
// Item 11: slow readers.

// A ~40 KB/s reader got its final status 74 s after the run ended; ~31 KB/s
// readers were reset without one.
TEST(LabdStream, ASlowReaderGetsTheEndPromptlyAndContiguousFrames) {
  Labd d(tempDb("slowreader"));
  const auto p = d.port();
  const long long id = startRun(p, {{"duration", 6}});
  WsClient ws(p, "/ws/runs/" + std::to_string(id), "", 4096);
  std::size_t next = 0, bytes = 0;
  json status, metrics;
  std::chrono::steady_clock::time_point gotEnd;
  const auto t0 = std::chrono::steady_clock::now();
  for (json f = ws.next(std::chrono::seconds(60)); !f.is_null(); f = ws.next(std::chrono::seconds(60))) {
    const std::string text = f.dump();
    bytes += text.size();
    // Read at about 30 KB/s.
    std::this_thread::sleep_until(t0 + std::chrono::duration<double>(static_cast<double>(bytes) / 30000.0));
    const std::string type = f.value("type", "");
    if (type == "samples") {
      EXPECT_EQ(f["first"].get<std::size_t>(), next);
      next = f["first"].get<std::size_t>() + (f["count"].get<std::size_t>() - 1) * f["stride"].get<std::size_t>() + 1;
    } else if (type == "status") {
      status = f;
      gotEnd = std::chrono::steady_clock::now();
    } else if (type == "metrics") {
      metrics = f;
    }
  }
  EXPECT_EQ(status.value("status", ""), "completed");
  EXPECT_TRUE(metrics.contains("metrics"));
  EXPECT_EQ(next, 12001u) << "the frames did not reach the last row";
  const double late = std::chrono::duration<double>(gotEnd - t0).count() - 6.0;
  EXPECT_LT(late, 20.0) << "the final status came " << late << " s after the run's end";
}

// ---------------------------------------------------------------------------
// Item 13: the printed URL and binding beyond loopback.

// Beyond loopback labd needs accounts (issue 11): without an admin it refuses to
// start; with one it says that every request needs a user, and which URL to
// use on this machine.
TEST(LabdBind, IPv6InBracketsAndEveryInterfaceOnlyWithAccounts) {
  const auto db = tempDb("bind");
  auto [code, text] = runLabd({"--port", "0", "--db", db.string(), "--bind", "::1"}, 3);
  EXPECT_NE(text.find("http://[::1]:"), std::string::npos) << text;
  auto [code2, text2] = runLabd({"--port", "0", "--db", db.string(), "--bind", "0.0.0.0"}, 10);
  EXPECT_EQ(code2, 2) << text2;
  EXPECT_NE(text2.find("no admin account yet"), std::string::npos) << text2;
  auto [code3, text3] =
      runLabd({"--port", "0", "--db", db.string(), "--bind", "0.0.0.0", "--init-admin", "boss"}, 10);
  EXPECT_NE(text3.find("every network interface"), std::string::npos) << text3;
  EXPECT_NE(text3.find("http://127.0.0.1:"), std::string::npos) << text3;
  EXPECT_NE(text3.find("needs a signed-in user"), std::string::npos) << text3;
  (void)code;
  (void)code3;
}

// Security by default: nothing beyond loopback before an admin account exists.
TEST(LabdBind, BeyondLoopbackWithoutAnAdminIsRefused) {
  const auto db = tempDb("bindrefused");
  for (const char* address : {"0.0.0.0", "::"}) {
    auto [code, text] = runLabd({"--port", "0", "--db", db.string(), "--bind", address}, 10);
    EXPECT_EQ(code, 2) << address << ": " << text;
    EXPECT_NE(text.find("no admin account yet"), std::string::npos) << text;
    EXPECT_EQ(text.find("listening on"), std::string::npos) << "it listened: " << text;
  }
}
