// Regression tests of issue 18 (labd hardening), each against a real labd
// subprocess over real sockets: what a hostile or unlucky client, a damaged
// or full disk, a second instance or a crash did to labd, and what it must do
// now. Timing-free where possible; wall-clock waits have generous deadlines.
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
