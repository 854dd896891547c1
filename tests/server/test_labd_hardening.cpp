// Regression tests of issue 18 (labd hardening), each against a real labd
// subprocess over real sockets: what a hostile or unlucky client, a damaged
// or full disk, a second instance or a crash did to labd, and what it must do
// now. Timing-free where possible; wall-clock waits have generous deadlines.
#include "labd_client.hpp"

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

const std::string kWsHeaders =
    "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"
    "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";

long long startRun(unsigned short port, json body) {
  if (!body.contains("scenario")) body["scenario"] = "ch2-regulation";
  const auto r = post(port, "/api/runs", body);
  EXPECT_EQ(r.status, 201) << r.body;
  return r.j().value("id", 0LL);
}

json waitStored(unsigned short port, long long id, double seconds = 30) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  json j;
  while (std::chrono::steady_clock::now() < deadline) {
    j = get(port, "/api/runs/" + std::to_string(id)).j();
    if (j.value("stored", false)) return j;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return j;
}

// The status line's code of a raw answer ("HTTP/1.1 404 Not Found" → 404), 0 if none.
int statusOf(const std::string& answer) {
  if (answer.rfind("HTTP/1.1 ", 0) != 0 || answer.size() < 12) return 0;
  return std::atoi(answer.substr(9, 3).c_str());
}

// The body of a raw answer parsed as JSON (discarded when it is not JSON).
json bodyOf(const std::string& answer) {
  const auto at = answer.find("\r\n\r\n");
  if (at == std::string::npos) return json(json::value_t::discarded);
  return json::parse(answer.substr(at + 4), nullptr, false);
}

}  // namespace

// Item 1: a WebSocket upgrade whose target or Origin holds a byte that is not
// UTF-8 aborted labd (the error body's json::dump threw inside an Asio handler)
// and took the live run with it.
TEST(LabdContainment, InvalidUtf8InUpgradeTargetOrOriginKeepsLabdAndItsRunUp) {
  Labd d(tempDb("utf8"));
  const auto p = d.port();
  const long long id = startRun(p, {{"duration", 2.0}});
  const std::string host = "Host: 127.0.0.1:" + std::to_string(p) + "\r\n";

  const std::string badTarget = rawExchange(p, "GET /ws/runs/\xff HTTP/1.1\r\n" + host + kWsHeaders + "\r\n");
  EXPECT_EQ(statusOf(badTarget), 404) << badTarget;
  EXPECT_FALSE(bodyOf(badTarget).is_discarded()) << "the error body is not valid JSON: " << badTarget;
  ASSERT_TRUE(d.alive()) << "labd died on an upgrade to /ws/runs/\\xff";

  const std::string badOrigin = rawExchange(p, "GET /ws/runs/" + std::to_string(id) + " HTTP/1.1\r\n" + host +
                                                   "Origin: http://evil\xff.example\r\n" + kWsHeaders + "\r\n");
  EXPECT_EQ(statusOf(badOrigin), 403) << badOrigin;
  EXPECT_FALSE(bodyOf(badOrigin).is_discarded()) << badOrigin;
  ASSERT_TRUE(d.alive()) << "labd died on an Origin holding \\xff";

  // The same bytes in plain HTTP requests, in the target, a query and a header.
  for (const std::string& target : {std::string("/api/runs/\xff\xfe"), std::string("/api/runs?status=\xc3\x28"),
                                    std::string("/no\xff/file.js"), std::string("/api/runs/1/series?channels=\xff")}) {
    const std::string out = rawExchange(p, "GET " + target + " HTTP/1.1\r\n" + host + "X-Name: \xff\r\n\r\n");
    EXPECT_GE(statusOf(out), 400) << out;
    EXPECT_LT(statusOf(out), 500) << out;
    EXPECT_FALSE(bodyOf(out).is_discarded()) << out;
    ASSERT_TRUE(d.alive()) << "labd died on GET " << target;
  }

  // The run goes on and ends as it should, with all its samples.
  const json run = waitEnded(p, id);
  EXPECT_EQ(run["status"], "completed");
  EXPECT_EQ(run["samples"], 4001);
}

namespace {

// Overwrites the first page of table `table` with garbage, leaving the rest of
// the file (the runs table, the schema) readable.
void damageTable(const std::filesystem::path& db, const std::string& table) {
  long long page = 0, pageSize = 0;
  {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(h, ("SELECT rootpage FROM sqlite_master WHERE name='" + table + "'").c_str(), -1, &s, nullptr);
    if (sqlite3_step(s) == SQLITE_ROW) page = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    sqlite3_prepare_v2(h, "PRAGMA page_size", -1, &s, nullptr);
    if (sqlite3_step(s) == SQLITE_ROW) pageSize = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    sqlite3_exec(h, "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr);
    sqlite3_close(h);
  }
  ASSERT_GT(page, 1);
  ASSERT_GT(pageSize, 0);
  std::fstream f(db, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp((page - 1) * pageSize);
  const std::string garbage(static_cast<std::size_t>(pageSize), '\x5a');
  f.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
}

}  // namespace

// Item 2: an SQLite error while a WebSocket subscribes (a damaged file) aborted
// labd; HTTP already answered 500. Now the client gets an error frame.
TEST(LabdContainment, DamagedDatabaseDuringSubscribeGivesAnErrorFrame) {
  const auto db = tempDb("damaged");
  long long id = 0;
  {
    Labd d(db);
    id = startRun(d.port(), {{"mode", "fast"}, {"duration", 1.0}});
    ASSERT_TRUE(waitStored(d.port(), id).value("stored", false));
    ASSERT_EQ(d.terminate(), 0);
  }
  damageTable(db, "series");
  Labd d(db);
  const auto p = d.port();
  ASSERT_EQ(get(p, "/api/runs/" + std::to_string(id)).status, 200);  // the runs table is intact
  const auto series = get(p, "/api/runs/" + std::to_string(id) + "/series");
  EXPECT_EQ(series.status, 500) << series.body;
  EXPECT_EQ(series.j().value("error", ""), "internal");

  WsClient ws(p, "/ws/runs/" + std::to_string(id));
  const auto frames = ws.all(std::chrono::seconds(20));
  ASSERT_FALSE(frames.empty()) << "the stream closed without a word";
  EXPECT_EQ(frames.back().value("type", ""), "error") << frames.back().dump();
  EXPECT_FALSE(frames.back().value("detail", "").empty());
  ASSERT_TRUE(d.alive()) << "labd died on a subscribe to a damaged run";
  EXPECT_EQ(get(p, "/api/health").status, 200);
}

// ---------------------------------------------------------------------------
// Item 3: cross-site requests. (The browser side — a page of another origin
// trying a no-cors fetch, a text/plain form, DNS rebinding and framing — is
// tests/server/cross_site.mjs in headless Chromium.)

namespace {

struct RawAnswer {
  int status = 0;
  std::string text;
  json body;
  bool has(const std::string& header) const { return text.find(header) != std::string::npos; }
};

RawAnswer raw(unsigned short port, const std::string& method, const std::string& target, const std::string& headers,
              const std::string& body = "") {
  std::string req = method + " " + target + " HTTP/1.1\r\n" + headers + "Connection: close\r\n";
  if (!body.empty() || method != "GET") req += "Content-Length: " + std::to_string(body.size()) + "\r\n";
  req += "\r\n" + body;
  RawAnswer a;
  a.text = rawExchange(port, req, std::chrono::seconds(60));  // generous: the machine is shared
  a.status = statusOf(a.text);
  a.body = bodyOf(a.text);
  return a;
}

long long runsTotal(unsigned short port) { return get(port, "/api/runs").j().value("total", -1LL); }

}  // namespace

TEST(LabdCrossSite, StateChangingRequestsNeedJsonFromTheServersOwnOriginAndHost) {
  Labd d(tempDb("crosssite"), {"--allow-host", "lab.example.edu"});
  const auto p = d.port();
  const std::string host = "Host: 127.0.0.1:" + std::to_string(p) + "\r\n";
  const std::string body = R"({"scenario":"ch2-regulation","mode":"fast","duration":0.1})";
  const std::string json = "Content-Type: application/json\r\n";

  // A no-cors fetch or a form: text/plain, or form encoding, from another origin.
  auto a = raw(p, "POST", "/api/runs", host + "Content-Type: text/plain;charset=UTF-8\r\n", body);
  EXPECT_EQ(a.status, 415) << a.text;
  EXPECT_EQ(a.body.value("error", ""), "unsupported_media_type");
  a = raw(p, "POST", "/api/runs", host + "Content-Type: application/x-www-form-urlencoded\r\n", body);
  EXPECT_EQ(a.status, 415) << a.text;
  a = raw(p, "POST", "/api/runs", host, body);  // a body without a type
  EXPECT_EQ(a.status, 415) << a.text;
  // JSON, but from a page of another origin, or another site without an Origin.
  a = raw(p, "POST", "/api/runs", host + json + "Origin: http://evil.example\r\n", body);
  EXPECT_EQ(a.status, 403) << a.text;
  EXPECT_EQ(a.body.value("error", ""), "forbidden");
  a = raw(p, "POST", "/api/runs", host + json + "Origin: null\r\n", body);
  EXPECT_EQ(a.status, 403) << a.text;
  a = raw(p, "POST", "/api/runs", host + json + "Sec-Fetch-Site: cross-site\r\n", body);
  EXPECT_EQ(a.status, 403) << a.text;
  a = raw(p, "DELETE", "/api/runs/1", host + "Origin: http://evil.example\r\n");
  EXPECT_EQ(a.status, 403) << a.text;
  a = raw(p, "PUT", "/api/runs", host + "Origin: http://evil.example\r\n");  // whatever the route
  EXPECT_EQ(a.status, 403) << a.text;
  // Duplicate keys (a text/plain form's trick to smuggle JSON) are refused.
  a = raw(p, "POST", "/api/runs", host + json,
          R"({"scenario":"nope","mode":"fast","duration":0.1,"scenario":"ch2-regulation"})");
  EXPECT_EQ(a.status, 400) << a.text;
  EXPECT_EQ(a.body.value("error", ""), "bad_json");
  EXPECT_NE(a.body.value("detail", "").find("scenario"), std::string::npos);
  a = raw(p, "POST", "/api/runs", host + json, R"({"scenario":"ch2-regulation","params":{"k":8,"k":9}})");
  EXPECT_EQ(a.status, 400) << a.text;
  // DNS rebinding: a foreign name in Host, with a matching Origin, for reads, writes and streams.
  const std::string evilHost = "Host: evil.example:" + std::to_string(p) + "\r\n";
  a = raw(p, "GET", "/api/runs", evilHost);
  EXPECT_EQ(a.status, 403) << a.text;
  EXPECT_NE(a.body.value("detail", "").find("--allow-host"), std::string::npos);
  a = raw(p, "POST", "/api/runs", evilHost + json + "Origin: http://evil.example:" + std::to_string(p) + "\r\n", body);
  EXPECT_EQ(a.status, 403) << a.text;
  EXPECT_EQ(runsTotal(p), 0) << "a cross-site request started a run";

  // What is allowed: the server's own origin, no Origin (curl), localhost names, --allow-host.
  a = raw(p, "POST", "/api/runs", host + json + "Origin: http://127.0.0.1:" + std::to_string(p) + "\r\n", body);
  EXPECT_EQ(a.status, 201) << a.text;
  const long long id = a.body.value("id", 0LL);
  a = raw(p, "POST", "/api/runs", host + "Content-Type: application/json; charset=utf-8\r\nSec-Fetch-Site: same-origin\r\n", body);
  EXPECT_EQ(a.status, 201) << a.text;
  a = raw(p, "GET", "/api/health", "Host: localhost:" + std::to_string(p) + "\r\n");
  EXPECT_EQ(a.status, 200) << a.text;
  a = raw(p, "GET", "/api/health", "Host: lab.example.edu\r\n");
  EXPECT_EQ(a.status, 200) << a.text;
  waitEnded(p, id);
  a = raw(p, "POST", "/api/runs/" + std::to_string(id) + "/stop", host);  // curl -X POST: no body, no type
  EXPECT_EQ(a.status, 200) << a.text;
  a = raw(p, "DELETE", "/api/runs/" + std::to_string(id), host);
  EXPECT_EQ(a.status, 204) << a.text;

  // Every answer (errors included) forbids framing and sniffing.
  for (const auto& ans : {raw(p, "GET", "/", host), raw(p, "GET", "/api/nothing", host), raw(p, "GET", "/api/runs", evilHost)}) {
    EXPECT_TRUE(ans.has("Content-Security-Policy: ")) << ans.text.substr(0, 400);
    EXPECT_TRUE(ans.has("frame-ancestors 'none'")) << ans.text.substr(0, 400);
    EXPECT_TRUE(ans.has("X-Frame-Options: DENY"));
    EXPECT_TRUE(ans.has("X-Content-Type-Options: nosniff"));
    EXPECT_TRUE(ans.has("Referrer-Policy: "));
  }
}

TEST(LabdCrossSite, WebSocketUpgradesCheckHostAndOrigin) {
  Labd d(tempDb("crossws"));
  const auto p = d.port();
  const long long id = startRun(p, {{"mode", "fast"}, {"duration", 0.1}});
  waitStored(p, id);
  const std::string target = "GET /ws/runs/" + std::to_string(id) + " HTTP/1.1\r\n";
  const std::string port = std::to_string(p);
  // DNS rebinding: Host and Origin both the attacker's name (was 101 Switching Protocols).
  auto out = rawExchange(p, target + "Host: evil.example:" + port + "\r\nOrigin: http://evil.example:" + port + "\r\n" +
                                kWsHeaders + "\r\n");
  EXPECT_EQ(statusOf(out), 403) << out;
  out = rawExchange(p, target + "Host: 127.0.0.1:" + port + "\r\nOrigin: http://evil.example\r\n" + kWsHeaders + "\r\n");
  EXPECT_EQ(statusOf(out), 403) << out;
  WsClient own(p, "/ws/runs/" + std::to_string(id), "http://127.0.0.1:" + port);
  EXPECT_EQ(own.all().back().value("type", ""), "metrics");
}

// ---------------------------------------------------------------------------
// Item 4: memory on demand.

namespace {

// Resident memory of a process in MiB (VmRSS), or -1.
double rssMiB(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.substr(6).c_str()) / 1024.0;
  return -1;
}

// CPU seconds (user + system) a process has used so far.
double cpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = all.rfind(')');
  std::istringstream rest(all.substr(close + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i)
    if (i == 14 || i == 15) ticks += std::atof(field.c_str());
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

}  // namespace

// Two runs of 1760 s took 1 GB at once (the recorder was zero-filled for the
// whole duration); now memory grows with what is recorded.
TEST(LabdMemory, LongRunsTakeMemoryAsTheyRecordNotForTheirWholeDuration) {
  // 1000 s (the longest run a preset allows at Ts = 0.5 ms) of ch2-regulation is 19 channels ×
  // 2e6 rows ≈ 290 MiB at its end: two fit in 800 MiB, a third does not.
  Labd d(tempDb("longruns"), {"--memory-budget", "800"});
  const auto p = d.port();
  const double before = rssMiB(d.pid());
  const long long a = startRun(p, {{"duration", 1000}});
  const long long b = startRun(p, {{"duration", 1000}});
  ASSERT_GT(a, 0);
  ASSERT_GT(b, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const double during = rssMiB(d.pid());
  EXPECT_LT(during - before, 150) << "RSS went from " << before << " to " << during << " MiB";
  // A third one does not fit the memory budget: a clear 503, not an out-of-memory kill.
  const auto c = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"duration", 1000}});
  EXPECT_EQ(c.status, 503) << c.body;
  EXPECT_EQ(c.j().value("error", ""), "busy");
  EXPECT_NE(c.j().value("detail", "").find("MiB"), std::string::npos) << c.body;
  post(p, "/api/runs/" + std::to_string(a) + "/stop", json::object());
  post(p, "/api/runs/" + std::to_string(b) + "/stop", json::object());
}

// 40 concurrent POSTs got 23 runs past the cap of 16.
TEST(LabdMemory, TheRunCapHoldsUnderConcurrentStarts) {
  Labd d(tempDb("cap"));
  const auto p = d.port();
  std::atomic<int> created{0}, refused{0}, other{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < 40; ++i)
    threads.emplace_back([&] {
      const auto r = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"duration", 30}});
      if (r.status == 201) ++created;
      else if (r.status == 409) ++refused;
      else ++other;
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(created.load(), 16);
  EXPECT_EQ(refused.load(), 24);
  EXPECT_EQ(other.load(), 0);
  EXPECT_LE(get(p, "/api/health").j().value("runs_active", 99), 16);
  const json listing = get(p, "/api/runs?limit=100").j();
  for (const auto& r : listing["runs"])
    post(p, "/api/runs/" + std::to_string(r["id"].get<long long>()) + "/stop", json::object());
}

// 40 idle WebSocket clients of an 18 MB stored run took 1.5 GiB (a copy each).
TEST(LabdMemory, ReplaysOfAStoredRunShareOneCopy) {
  Labd d(tempDb("replays"));
  const auto p = d.port();
  const long long id = startRun(p, {{"mode", "fast"}, {"duration", 60}});  // 120001 rows × 19 channels
  ASSERT_TRUE(waitStored(p, id, 120).value("stored", false));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the run leave memory
  const double before = rssMiB(d.pid());
  std::vector<std::unique_ptr<WsClient>> clients;
  for (int i = 0; i < 40; ++i) clients.push_back(std::make_unique<WsClient>(p, "/ws/runs/" + std::to_string(id), "", 8192));
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  const double during = rssMiB(d.pid());
  // Shared: one copy of the 17 MiB series, not one each (40 × 17 MiB = 680 MiB). What each idle client
  // may hold is its queue of frames until its pace is known, up to 4 MiB (the streamer's
  // unmeasuredQueueBytes): 160 MiB for 40, measured here at 130–185 MiB in all.
  EXPECT_LT(during - before, 40 * 4 + 80) << "RSS went from " << before << " to " << during << " MiB with 40 idle replays";
  EXPECT_EQ(get(p, "/api/health").status, 200);
}

// Exports were built whole in memory (CSV of an 87 MiB run: 480 MiB peak).
TEST(LabdMemory, ExportsAreStreamed) {
  Labd d(tempDb("exports"));
  const auto p = d.port();
  const long long id = startRun(p, {{"mode", "fast"}, {"duration", 60}});
  ASSERT_TRUE(waitStored(p, id, 180).value("stored", false));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double before = rssMiB(d.pid());
  double peak = before;
  std::atomic<bool> done{false};
  std::thread watch([&] {
    while (!done) {
      peak = std::max(peak, rssMiB(d.pid()));
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  std::vector<std::thread> exports;
  std::atomic<int> chunked{0};
  std::vector<std::size_t> sizes(6);
  for (int i = 0; i < 6; ++i)
    exports.emplace_back([&, i] {
      const auto out = rawExchange(p, "GET /api/runs/" + std::to_string(id) + "/export.csv HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                                      "Connection: close\r\n\r\n");
      if (out.find("Transfer-Encoding: chunked") != std::string::npos) ++chunked;
      sizes[static_cast<std::size_t>(i)] = out.size();
    });
  for (auto& t : exports) t.join();
  done = true;
  watch.join();
  EXPECT_EQ(chunked.load(), 6);
  for (auto s : sizes) EXPECT_GT(s, 20u << 20);  // the whole CSV came
  EXPECT_LT(peak - before, 120) << "RSS went from " << before << " to " << peak << " MiB during 6 exports";
}

// ---------------------------------------------------------------------------
// Item 5: blocking work is off the I/O threads.

TEST(LabdWorkers, HealthAnswersWhileExportsAreBuilt) {
  Labd d(tempDb("workers"));
  const auto p = d.port();
  const long long id = startRun(p, {{"mode", "fast"}, {"duration", 60}});
  ASSERT_TRUE(waitStored(p, id, 180).value("stored", false));
  std::vector<std::thread> exports;
  for (int i = 0; i < 6; ++i)
    exports.emplace_back([&] {
      rawExchange(p, "GET /api/runs/" + std::to_string(id) + "/export.json HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
    });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  double worst = 0;
  for (int i = 0; i < 10; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(get(p, "/api/health").status, 200);
    worst = std::max(worst, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (auto& t : exports) t.join();
  // Generous (the machine is shared): the bar is "not seconds" (it was 9.9 s).
  EXPECT_LT(worst, 1.5) << "health took " << worst << " s while exports ran";
}

// ---------------------------------------------------------------------------
// Item 6: unstoppable runs.

TEST(LabdRuns, SpeedHasAFloorAndStopWakesASlowRun) {
  Labd d(tempDb("slowspeed"));
  const auto p = d.port();
  for (double speed : {1e-300, 1e-4, 0.0099}) {
    const auto r = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"speed", speed}});
    EXPECT_EQ(r.status, 400) << speed;
    EXPECT_EQ(r.j().value("error", ""), "out_of_range");
    EXPECT_NE(r.j().value("detail", "").find("[0.01, 100]"), std::string::npos) << r.body;
  }
  const long long id = startRun(p, {{"speed", 0.01}, {"duration", 10}});
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(post(p, "/api/runs/" + std::to_string(id) + "/stop", json::object()).status, 200);
  const json run = waitEnded(p, id, 20);
  EXPECT_EQ(run["status"], "stopped");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  // SIGTERM with a slow run: labd stops it and exits.
  startRun(p, {{"speed", 0.01}, {"duration", 100}});
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(d.terminate(), 0);
}

// ---------------------------------------------------------------------------
// Item 7: out of file descriptors.

// The acceptor hung for good (1 run in 8 of the test below): making room, the
// tracker looked at a busy session whose connection ended on another thread at
// that moment; the tracker's reference was then the last, and the session's
// destructor took the tracker's lock, already held. Here the session ends
// exactly then, every time.
namespace {

class EndsWhileLookedAt : public rl::server::TrackedSession {
 public:
  std::shared_ptr<EndsWhileLookedAt>* owner = nullptr;
  std::shared_ptr<rl::server::ConnectionTracker> tracker;
  std::list<std::weak_ptr<rl::server::TrackedSession>>::iterator it;
  ~EndsWhileLookedAt() override { tracker->removeHttp(it); }
  bool idle() const override {
    owner->reset();  // the connection ends on another thread: the tracker holds the last reference
    return false;
  }
  void closeIfIdle() override {}
};

}  // namespace

TEST(LabdConnections, MakingRoomWhileABusyConnectionEndsDoesNotDeadlock) {
  auto tracker = std::make_shared<rl::server::ConnectionTracker>(4);
  auto session = std::make_shared<EndsWhileLookedAt>();
  session->owner = &session;
  session->tracker = tracker;
  session->it = tracker->addHttp(session);
  ASSERT_EQ(tracker->count(), 1u);
  auto done = std::make_shared<std::atomic<int>>(-1);
  std::thread([tracker, done] { *done = tracker->evictIdle() ? 1 : 0; }).detach();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (*done < 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_GE(done->load(), 0) << "evictIdle deadlocked on the tracker's own lock";
  EXPECT_EQ(done->load(), 0) << "no session was idle";
  EXPECT_EQ(tracker->count(), 0u) << "the ended session left the tracker";
}

TEST(LabdConnections, OutOfDescriptorsDoesNotSpinAndHealthStillAnswers) {
  Labd d(tempDb("nofile"), {}, [] {
    rlimit rl{256, 256};
    setrlimit(RLIMIT_NOFILE, &rl);
  });
  const auto p = d.port();
  net::io_context ioc;
  std::vector<std::unique_ptr<tcp::socket>> idle;
  for (int i = 0; i < 400; ++i) {
    auto s = std::make_unique<tcp::socket>(ioc);
    beast::error_code ec;
    s->connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), p), ec);
    if (!ec) idle.push_back(std::move(s));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const double cpu0 = cpuSeconds(d.pid());
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const double cpu = cpuSeconds(d.pid()) - cpu0;
  EXPECT_LT(cpu, 0.8) << "labd used " << cpu << " s of CPU in 2 s with 400 idle connections (it spun on accept)";
  const auto t0 = std::chrono::steady_clock::now();
  const auto h = get(p, "/api/health");
  EXPECT_EQ(h.status, 200);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  ASSERT_TRUE(d.alive());
}

// ---------------------------------------------------------------------------
// Items 8–10, 12: storage.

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
