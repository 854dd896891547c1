// labd against real sockets: API round trips, the WebSocket stream, gain
// changes mid-run, persistence across restarts, kill -9 during a run, and a
// corpus of malformed requests. labd runs as a subprocess on a free port.
#include "labd_client.hpp"

#include "robustlab/db/database.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>

using namespace labd_test;

namespace {

const char* kScenario = "ch2-regulation";

long long startRun(unsigned short port, json body) {
  if (!body.contains("scenario")) body["scenario"] = kScenario;
  const auto r = post(port, "/api/runs", body);
  EXPECT_EQ(r.status, 201) << r.body;
  return r.j().value("id", 0LL);
}

std::string readFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

json waitStored(unsigned short port, long long id) {
  json j;
  for (int i = 0; i < 500; ++i) {
    j = get(port, "/api/runs/" + std::to_string(id)).j();
    if (j.value("stored", false)) return j;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return j;
}

// The whole stored series of a run, by channel name.
json fullSeries(unsigned short port, long long id) {
  return get(port, "/api/runs/" + std::to_string(id) + "/series?max_points=100000000").j();
}

}  // namespace

TEST(LabdApi, CatalogueAndErrors) {
  Labd d(tempDb("catalogue"));
  const auto p = d.port();
  auto h = get(p, "/api/health");
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(h.j()["status"], "ok");

  auto s = get(p, "/api/scenarios").j();
  ASSERT_TRUE(s.is_array());
  ASSERT_FALSE(s.empty());
  const auto listed = [&](const nlohmann::json& ids, bool objects) {
    for (const auto& e : ids)
      if ((objects ? e["id"] : e) == kScenario) return true;
    return false;
  };
  EXPECT_TRUE(listed(s, true)) << kScenario << " not served";

  auto c = get(p, "/api/controllers").j();
  ASSERT_TRUE(c.is_array());
  bool sawSmc = false;
  for (const auto& e : c) {
    if (e["id"] != "smc") continue;
    sawSmc = true;
    ASSERT_FALSE(e["params"].empty());
    for (const auto& ps : e["params"])
      for (const char* key : {"name", "unit", "default", "min", "max", "tunable", "shape"}) EXPECT_TRUE(ps.contains(key)) << key;
    EXPECT_FALSE(e["signals"].empty());
  }
  EXPECT_TRUE(sawSmc);

  auto cond = post(p, "/api/conditions", {{"scenario", kScenario}, {"controller", "smc"}, {"params", {{"k", 8}}}});
  EXPECT_EQ(cond.status, 200) << cond.body;
  EXPECT_TRUE(cond.j().contains("all_hold"));
  EXPECT_TRUE(cond.j()["conditions"].is_array());

  auto bad = post(p, "/api/runs", {{"scenario", "no-such"}});
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(bad.j()["error"], "unknown_scenario");
  EXPECT_TRUE(listed(bad.j()["allowed"], false)) << bad.body;
  auto badCtrl = post(p, "/api/runs", {{"scenario", kScenario}, {"controller", "nope"}});
  EXPECT_EQ(badCtrl.j()["error"], "unknown_controller");
  EXPECT_TRUE(badCtrl.j()["allowed"].is_array());
  auto badParam = post(p, "/api/runs", {{"scenario", kScenario}, {"params", {{"kk", 1}}}});
  EXPECT_EQ(badParam.j()["error"], "unknown_parameter");
  auto range = post(p, "/api/runs", {{"scenario", kScenario}, {"params", {{"k", -1}}}});
  EXPECT_EQ(range.j()["error"], "out_of_range");
  auto size = post(p, "/api/runs", {{"scenario", kScenario}, {"params", {{"k", {1, 2, 3}}}}});
  EXPECT_EQ(size.j()["error"], "wrong_size");
  auto type = post(p, "/api/runs", {{"scenario", kScenario}, {"params", {{"k", "big"}}}});
  EXPECT_EQ(type.j()["error"], "wrong_type");
  auto json400 = request(p, http::verb::post, "/api/runs", "{\"scenario\":");
  EXPECT_EQ(json400.status, 400);
  EXPECT_EQ(json400.j()["error"], "bad_json");
  // Issue 17 #6: the API's numbers through the shared parser and the preset's bounds.
  auto overflow = request(p, http::verb::post, "/api/runs", "{\"scenario\": \"" + std::string(kScenario) + "\", \"duration\": 1e400}");
  EXPECT_EQ(overflow.status, 400);
  EXPECT_EQ(overflow.j()["error"], "out_of_range") << overflow.body;
  EXPECT_NE(overflow.j()["detail"].get<std::string>().find("1e400"), std::string::npos) << overflow.body;
  auto tiny = post(p, "/api/runs", {{"scenario", kScenario}, {"duration", 1e-9}});
  EXPECT_EQ(tiny.status, 400);
  EXPECT_NE(tiny.body.find("shorter than one control period"), std::string::npos) << tiny.body;
  auto hexLimit = get(p, "/api/runs?limit=0x10");
  EXPECT_EQ(hexLimit.status, 400);
  EXPECT_EQ(hexLimit.j()["error"], "wrong_type") << hexLimit.body;
  EXPECT_NE(hexLimit.body.find("'0x10' is not a number"), std::string::npos) << hexLimit.body;
  auto bigLimit = get(p, "/api/runs?limit=501");
  EXPECT_EQ(bigLimit.j()["error"], "out_of_range") << bigLimit.body;
  EXPECT_NE(bigLimit.body.find("[1, 500]"), std::string::npos) << bigLimit.body;
  auto badVariant = post(p, "/api/runs", {{"scenario", kScenario}, {"variant", "nope"}});
  EXPECT_EQ(badVariant.status, 400);
  EXPECT_NE(badVariant.body.find("no variant 'nope'"), std::string::npos) << badVariant.body;
  EXPECT_EQ(get(p, "/api/runs/12345").status, 404);
  EXPECT_EQ(get(p, "/api/runs/12345").j()["error"], "not_found");
  EXPECT_EQ(request(p, http::verb::put, "/api/runs").status, 405);
  auto big = request(p, http::verb::post, "/api/runs", std::string(200 * 1024, ' '));
  EXPECT_EQ(big.status, 413);
  EXPECT_EQ(get(p, "/").status, 200);  // the built-in page
}

TEST(LabdApi, RunRoundTrip) {
  Labd d(tempDb("roundtrip"));
  const auto p = d.port();
  const long long id = startRun(p, {{"mode", "fast"}});
  ASSERT_GT(id, 0);
  const json run = waitEnded(p, id);
  EXPECT_EQ(run["status"], "completed");
  EXPECT_EQ(run["scenario"], kScenario);
  EXPECT_EQ(run["controller"], "smc");
  EXPECT_EQ(run["steps"], 10000);
  ASSERT_TRUE(run["metrics"].is_array());
  EXPECT_EQ(run["metrics"].size(), 2u);
  EXPECT_TRUE(run["metrics"][0]["metrics"].contains("settling_time"));
  EXPECT_EQ(run["params"]["k"], json({8.0, 8.0}));
  EXPECT_EQ(run["channels"][0]["name"], "t");
  waitStored(p, id);

  // The CSV export is byte-identical to `labctl run --csv`.
  const auto csv = get(p, "/api/runs/" + std::to_string(id) + "/export.csv");
  EXPECT_EQ(csv.status, 200);
  const auto ref = tempDb("labctl").replace_extension(".csv");
  const std::string cmd = std::string(LABCTL_PATH) + " run " + kScenario + " --csv " + ref.string() + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_TRUE(csv.body == readFile(ref)) << "export.csv differs from labctl's CSV";

  // Series: full, windowed, min–max decimated.
  const json full = fullSeries(p, id);
  EXPECT_EQ(full["total"], 10001);
  EXPECT_FALSE(full["decimated"].get<bool>());
  const json dec = get(p, "/api/runs/" + std::to_string(id) + "/series?channels=t,tau1&max_points=200").j();
  EXPECT_TRUE(dec["decimated"].get<bool>());
  EXPECT_LE(dec["data"][0].size(), 200u);
  // Decimation keeps the extremes of tau1.
  const auto& tau = full["data"][4];
  double mx = -1e300, mn = 1e300, dmx = -1e300, dmn = 1e300;
  for (const auto& v : tau) mx = std::max(mx, v.get<double>()), mn = std::min(mn, v.get<double>());
  for (const auto& v : dec["data"][1]) dmx = std::max(dmx, v.get<double>()), dmn = std::min(dmn, v.get<double>());
  EXPECT_EQ(mx, dmx);
  EXPECT_EQ(mn, dmn);
  const json win = get(p, "/api/runs/" + std::to_string(id) + "/series?channels=t&from=1&to=2").j();
  EXPECT_EQ(win["total"], 2001);
  EXPECT_EQ(win["data"][0][0], 1.0);

  EXPECT_EQ(get(p, "/api/runs/" + std::to_string(id) + "/series?channels=nope").status, 400);
  const auto ej = get(p, "/api/runs/" + std::to_string(id) + "/export.json").j();
  EXPECT_EQ(ej["data"][0].size(), 10001u);
  const auto rep = get(p, "/api/runs/" + std::to_string(id) + "/report.html");
  EXPECT_EQ(rep.status, 200);
  EXPECT_NE(rep.body.find("<svg"), std::string::npos);
  EXPECT_NE(rep.body.find("settling_time"), std::string::npos);
  EXPECT_EQ(rep.body.find("<script"), std::string::npos);

  // List, filter, paging, compare.
  const long long id2 = startRun(p, {{"mode", "fast"}, {"params", {{"k", 20}}}});
  waitStored(p, id2);  // the list filters the stored rows
  auto list = get(p, "/api/runs?scenario=ch2-regulation&status=completed&limit=1").j();
  EXPECT_EQ(list["total"], 2);
  ASSERT_EQ(list["runs"].size(), 1u);
  EXPECT_EQ(list["runs"][0]["id"], id2);
  EXPECT_EQ(get(p, "/api/runs?status=bogus").status, 400);
  EXPECT_EQ(get(p, "/api/runs?controller=ctc").j()["total"], 0);
  const auto cmp = get(p, "/api/compare?ids=" + std::to_string(id) + "," + std::to_string(id2)).j();
  EXPECT_EQ(cmp["runs"].size(), 2u);
  EXPECT_EQ(cmp["series"]["t"].size(), cmp["series"][std::to_string(id)]["q1"].size());
  const auto cr = get(p, "/api/compare/report.html?ids=" + std::to_string(id) + "," + std::to_string(id2));
  EXPECT_EQ(cr.status, 200);
  EXPECT_NE(cr.body.find("<svg"), std::string::npos);

  // Conditions of a run's gains with an override.
  auto rc = post(p, "/api/runs/" + std::to_string(id) + "/conditions", {{"params", {{"k", 30}}}});
  EXPECT_EQ(rc.status, 200) << rc.body;

  // Stop a realtime run; delete runs.
  const long long id3 = startRun(p, {{"duration", 30}});
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  auto st = post(p, "/api/runs/" + std::to_string(id3) + "/stop", json::object());
  EXPECT_EQ(st.status, 200);
  // The answer carries the end status when the loop has ended within its short wait,
  // "stopping" otherwise (a loaded machine); the run then ends as stopped.
  const std::string stopStatus = st.j()["status"];
  EXPECT_TRUE(stopStatus == "stopped" || stopStatus == "stopping") << stopStatus;
  std::string finalStatus;
  for (int i = 0; i < 100; ++i) {
    finalStatus = get(p, "/api/runs/" + std::to_string(id3)).j()["status"];
    if (finalStatus != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(finalStatus, "stopped");
  EXPECT_EQ(request(p, http::verb::delete_, "/api/runs/" + std::to_string(id2)).status, 204);
  EXPECT_EQ(get(p, "/api/runs/" + std::to_string(id2)).status, 404);
  EXPECT_EQ(request(p, http::verb::delete_, "/api/runs/" + std::to_string(id2)).status, 404);
}

TEST(LabdStream, OrderedWithoutGapsAndEqualToStoredSeries) {
  Labd d(tempDb("stream"));
  const auto p = d.port();
  const long long id = startRun(p, {{"duration", 1.0}});
  // Both clients read as the frames come (a client that stops reading is decimated by design:
  // LabdStream.TwentyClients… and ASlowReader…).
  WsClient ws(p, "/ws/runs/" + std::to_string(id));
  std::vector<json> first, second;
  std::thread readFirst([&] { first = ws.all(); });
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  WsClient late(p, "/ws/runs/" + std::to_string(id));  // joins mid-run
  std::thread readLate([&] { second = late.all(); });
  readFirst.join();
  readLate.join();

  auto check = [&](const std::vector<json>& frames) {
    ASSERT_GE(frames.size(), 4u);
    EXPECT_EQ(frames.front()["type"], "header");
    EXPECT_EQ(frames.front()["channels"][0]["name"], "t");
    EXPECT_EQ(frames.front()["joints"].size(), 2u);
    std::size_t next = 0;
    std::vector<std::vector<double>> cols(frames.front()["channels"].size());
    bool sawStatus = false, sawMetrics = false;
    for (const auto& f : frames) {
      if (f["type"] == "samples") {
        EXPECT_FALSE(sawStatus) << "samples after the status frame";
        EXPECT_EQ(f["first"].get<std::size_t>(), next) << "gap or overlap in the stream";
        EXPECT_EQ(f["stride"], 1);
        EXPECT_FALSE(f["decimated"].get<bool>());
        next += f["count"].get<std::size_t>();
        for (std::size_t c = 0; c < cols.size(); ++c)
          for (const auto& v : f["data"][c]) cols[c].push_back(v.get<double>());
      } else if (f["type"] == "status") {
        sawStatus = true;
        EXPECT_EQ(f["status"], "completed");
      } else if (f["type"] == "metrics") {
        sawMetrics = true;
        EXPECT_TRUE(sawStatus);
      }
    }
    EXPECT_TRUE(sawStatus);
    EXPECT_TRUE(sawMetrics);
    EXPECT_EQ(frames.back()["type"], "metrics");
    EXPECT_EQ(next, 2001u);
    const json stored = fullSeries(p, id);
    ASSERT_EQ(stored["total"], next);
    for (std::size_t c = 0; c < cols.size(); ++c) EXPECT_EQ(json(cols[c]), stored["data"][c]) << "channel " << c;
  };
  check(first);
  check(second);
  // A client joining after the end gets the stored run.
  waitStored(p, id);
  WsClient after(p, "/ws/runs/" + std::to_string(id));
  check(after.all());
}

TEST(LabdStream, TwentyClientsLoseNothingAndSlowClientsAreDecimated) {
  Labd d(tempDb("twenty"));
  const auto p = d.port();
  const long long id = startRun(p, {{"duration", 1.0}});
  std::vector<std::unique_ptr<WsClient>> clients;
  for (int i = 0; i < 20; ++i) clients.push_back(std::make_unique<WsClient>(p, "/ws/runs/" + std::to_string(id)));
  std::vector<std::size_t> totals(20, 0);
  std::vector<std::thread> readers;
  for (int i = 0; i < 20; ++i)
    readers.emplace_back([&, i] {
      for (const auto& f : clients[static_cast<std::size_t>(i)]->all())
        if (f["type"] == "samples" && f["stride"] == 1) totals[static_cast<std::size_t>(i)] += f["count"].get<std::size_t>();
    });
  for (auto& t : readers) t.join();
  for (auto n : totals) EXPECT_EQ(n, 2001u);

  // A client that does not read for a while gets decimated frames, told so.
  const long long id2 = startRun(p, {{"mode", "realtime"}, {"duration", 10.0}, {"speed", 10.0}});
  WsClient slow(p, "/ws/runs/" + std::to_string(id2), "", 4096);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  bool decimated = false;
  std::size_t next = 0;
  for (const auto& f : slow.all()) {
    if (f["type"] != "samples") continue;
    EXPECT_EQ(f["first"].get<std::size_t>(), next);
    next = f["first"].get<std::size_t>() + (f["count"].get<std::size_t>() - 1) * f["stride"].get<std::size_t>() + 1;
    if (f["decimated"].get<bool>()) decimated = true;
  }
  // The socket buffers may absorb everything on a fast machine; decimation is then not needed.
  if (!decimated) GTEST_SKIP() << "the kernel buffered the whole stream; no decimation was needed";
}

TEST(LabdStream, OriginCheckOnUpgrade) {
  Labd d(tempDb("origin"), {"--allow-origin", "http://localhost:5173"});
  const auto p = d.port();
  const long long id = startRun(p, {{"mode", "fast"}, {"duration", 0.1}});
  waitEnded(p, id);
  const std::string ws = "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"
                         "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";
  const std::string target = "GET /ws/runs/" + std::to_string(id) + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(p) + "\r\n";
  const std::string evil = rawExchange(p, target + "Origin: http://evil.example\r\n" + ws + "\r\n");
  EXPECT_EQ(evil.rfind("HTTP/1.1 403", 0), 0u) << evil;
  EXPECT_NE(evil.find("forbidden"), std::string::npos);
  const std::string unknown = rawExchange(p, "GET /ws/runs/999 HTTP/1.1\r\nHost: 127.0.0.1\r\n" + ws + "\r\n");
  EXPECT_EQ(unknown.rfind("HTTP/1.1 404", 0), 0u) << unknown;
  // The server's own origin, a configured one, and none at all are accepted.
  for (const std::string& origin : {"http://127.0.0.1:" + std::to_string(p), std::string("http://localhost:5173"), std::string()}) {
    WsClient c(p, "/ws/runs/" + std::to_string(id), origin);
    const auto frames = c.all();
    ASSERT_FALSE(frames.empty()) << origin;
    EXPECT_EQ(frames.front()["type"], "header");
    EXPECT_EQ(frames.back()["type"], "metrics");
  }
}

TEST(LabdGains, ChangeMidRunIsAnEventAndChangesTheControl) {
  Labd d(tempDb("gains"));
  const auto p = d.port();
  const long long id = startRun(p, {{"duration", 1.5}});
  WsClient ws(p, "/ws/runs/" + std::to_string(id));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto patch = request(p, http::verb::patch, "/api/runs/" + std::to_string(id) + "/params", R"({"k": [40, 40]})");
  ASSERT_EQ(patch.status, 200) << patch.body;
  EXPECT_EQ(patch.j()["applied"]["k"], json({40.0, 40.0}));
  // Bad changes are refused with a clear error.
  auto bad = request(p, http::verb::patch, "/api/runs/" + std::to_string(id) + "/params", R"({"kk": 1})");
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(bad.j()["error"], "unknown_parameter");
  EXPECT_TRUE(bad.j()["allowed"].is_array());
  bad = request(p, http::verb::patch, "/api/runs/" + std::to_string(id) + "/params", R"({"k": -5})");
  EXPECT_EQ(bad.j()["error"], "out_of_range");
  bad = request(p, http::verb::patch, "/api/runs/" + std::to_string(id) + "/params", R"({"k": [1,2,3]})");
  EXPECT_EQ(bad.j()["error"], "wrong_size");

  bool sawEvent = false;
  for (const auto& f : ws.all())
    if (f["type"] == "event") {
      sawEvent = true;
      EXPECT_EQ(f["event"]["name"], "k");
    }
  EXPECT_TRUE(sawEvent);
  const json run = waitEnded(p, id);
  ASSERT_EQ(run["events"].size(), 1u);
  const json ev = run["events"][0];
  EXPECT_EQ(ev["name"], "k");
  EXPECT_EQ(ev["old"], json({8.0, 8.0}));
  EXPECT_EQ(ev["new"], json({40.0, 40.0}));
  const double te = ev["t"].get<double>();
  EXPECT_GT(te, 0.2);
  EXPECT_LT(te, 1.5);
  EXPECT_EQ(run["params_now"]["k"], json({40.0, 40.0}));
  auto late = request(p, http::verb::patch, "/api/runs/" + std::to_string(id) + "/params", R"({"k": 9})");
  EXPECT_EQ(late.status, 409);
  EXPECT_EQ(late.j()["error"], "not_running");

  // Same run without the change: identical before the event, different after.
  const long long base = startRun(p, {{"duration", 1.5}, {"mode", "fast"}});
  waitEnded(p, base);
  const json a = fullSeries(p, id), b = fullSeries(p, base);
  ASSERT_EQ(a["total"], b["total"]);
  const auto& t = a["data"][0];
  double maxBefore = 0, maxAfter = 0;
  for (std::size_t c : {4u, 8u})
    for (std::size_t r = 0; r < t.size(); ++r) {
      const double diff = std::abs(a["data"][c][r].get<double>() - b["data"][c][r].get<double>());
      if (t[r].get<double>() < te) maxBefore = std::max(maxBefore, diff);
      else maxAfter = std::max(maxAfter, diff);
    }
  EXPECT_EQ(maxBefore, 0.0);
  EXPECT_GT(maxAfter, 1e-6);

  // "Run again" sends the run's gain changes as scheduled ones: the same run, sample for sample, and
  // the stored events say they were scheduled.
  const long long again = startRun(p, {{"duration", 1.5}, {"mode", "fast"},
                                       {"gain_changes", json::array({{{"t", te}, {"name", "k"}, {"value", {40, 40}}}})}});
  const json rerun = waitEnded(p, again);
  ASSERT_EQ(rerun["events"].size(), 1u) << rerun.dump();
  EXPECT_EQ(rerun["events"][0]["t"], ev["t"]);
  EXPECT_EQ(rerun["events"][0]["old"], ev["old"]);
  EXPECT_EQ(rerun["events"][0]["scheduled"], true);
  EXPECT_FALSE(ev.contains("scheduled"));
  EXPECT_EQ(fullSeries(p, again)["data"], a["data"]);
  // Bad schedules are refused before the run starts, naming what is wrong and what is allowed.
  auto refused = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"gain_changes", json::array({{{"t", 0.5}, {"name", "kk"}, {"value", 1}}})}});
  EXPECT_EQ(refused.status, 400);
  EXPECT_NE(refused.body.find("has no parameter 'kk'; tunable: "), std::string::npos) << refused.body;
  EXPECT_TRUE(refused.j()["allowed"].is_array());
  refused = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"duration", 1}, {"gain_changes", json::array({{{"t", 2}, {"name", "k"}, {"value", 1}}})}});
  EXPECT_EQ(refused.status, 400);
  EXPECT_NE(refused.body.find("allowed: [0, 1) s"), std::string::npos) << refused.body;
  refused = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"gain_changes", json::array({{{"t", 0.5}, {"name", "k"}}})}});
  EXPECT_EQ(refused.status, 400);
  EXPECT_NE(refused.body.find("gain_changes[0] must be {t, name, value}"), std::string::npos) << refused.body;
  refused = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"gain_changes", {{"k", 1}}}});
  EXPECT_EQ(refused.status, 400);
}

TEST(LabdGains, NonTunableParameterIsRefused) {
  Labd d(tempDb("nontunable"));
  const auto p = d.port();
  // A parameter that is not tunable during a run (if any controller has one).
  for (const auto& c : get(p, "/api/controllers").j())
    for (const auto& ps : c["params"])
      if (!ps["tunable"].get<bool>()) {
        bool listed = false;
        for (const auto& s : get(p, "/api/scenarios").j())
          for (const auto& sc : s["controllers"])
            if (sc["id"] == c["id"]) listed = true;
        if (!listed) continue;
        std::string scenario;
        for (const auto& s : get(p, "/api/scenarios").j())
          for (const auto& sc : s["controllers"])
            if (sc["id"] == c["id"] && scenario.empty()) scenario = s["id"];
        const long long r = startRun(p, {{"scenario", scenario}, {"controller", c["id"]}, {"duration", 5}});
        auto nt = request(p, http::verb::patch, "/api/runs/" + std::to_string(r) + "/params",
                          json{{ps["name"].get<std::string>(), ps["default"]}}.dump());
        EXPECT_EQ(nt.status, 400);
        EXPECT_EQ(nt.j()["error"], "not_tunable") << nt.body;
        post(p, "/api/runs/" + std::to_string(r) + "/stop", json::object());
        return;
      }
  GTEST_SKIP() << "no registered controller has a parameter fixed during a run";
}

TEST(LabdStorage, RunsSurviveARestart) {
  const auto db = tempDb("restart");
  long long fast = 0, rt = 0;
  std::string csv;
  json metrics;
  {
    Labd d(db);
    fast = startRun(d.port(), {{"mode", "fast"}});
    metrics = waitStored(d.port(), fast)["metrics"];
    csv = get(d.port(), "/api/runs/" + std::to_string(fast) + "/export.csv").body;
    rt = startRun(d.port(), {{"duration", 60}});
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    EXPECT_EQ(d.terminate(), 0);  // graceful: the running run is stopped and stored
  }
  Labd d(db);
  const json a = get(d.port(), "/api/runs/" + std::to_string(fast)).j();
  EXPECT_EQ(a["status"], "completed");
  EXPECT_EQ(a["metrics"], metrics);
  EXPECT_EQ(get(d.port(), "/api/runs/" + std::to_string(fast) + "/export.csv").body, csv);
  const json b = get(d.port(), "/api/runs/" + std::to_string(rt)).j();
  EXPECT_EQ(b["status"], "stopped");
  EXPECT_GT(b["steps"].get<long long>(), 100);
  EXPECT_EQ(fullSeries(d.port(), rt)["total"].get<long long>(), b["samples"].get<long long>());
  EXPECT_GE(b["samples"].get<long long>(), b["steps"].get<long long>());
  EXPECT_TRUE(b["metrics"].is_array());
}

TEST(LabdStorage, KillNineDuringARun) {
  const auto db = tempDb("kill9");
  long long done = 0, running = 0;
  {
    Labd d(db);
    done = startRun(d.port(), {{"mode", "fast"}});
    ASSERT_TRUE(waitStored(d.port(), done).value("stored", false));
    running = startRun(d.port(), {{"duration", 60}});
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    d.kill9();
  }
  {
    rl::db::Database check(db);
    EXPECT_EQ(check.integrityCheck(), "ok");
  }
  Labd d(db);
  const json a = get(d.port(), "/api/runs/" + std::to_string(done)).j();
  EXPECT_EQ(a["status"], "completed");
  EXPECT_EQ(fullSeries(d.port(), done)["total"], 10001);
  const json b = get(d.port(), "/api/runs/" + std::to_string(running)).j();
  EXPECT_EQ(b["status"], "interrupted");  // with its flushed samples: test_labd_hardening.cpp
  EXPECT_EQ(get(d.port(), "/api/runs?status=interrupted").j()["total"], 1);
}

// A deterministic corpus of malformed requests: every answer is a 4xx or a closed connection.
TEST(LabdRobustness, MalformedCorpus) {
  Labd d(tempDb("corpus"));
  const auto p = d.port();
  const long long finished = startRun(p, {{"mode", "fast"}, {"duration", 0.5}});
  waitEnded(p, finished);
  const std::string fin = std::to_string(finished);
  std::mt19937 rng(20261214);
  auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  auto randText = [&](std::size_t n, bool binary) {
    std::string s;
    for (std::size_t i = 0; i < n; ++i) s += binary ? static_cast<char>(rng() & 0xff) : static_cast<char>(' ' + rng() % 95);
    return s;
  };
  auto req = [&](const std::string& method, const std::string& target, const std::string& body,
                 const std::string& extra = "") {
    return method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n" + extra +
           "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  };
  const std::string valid = R"({"scenario":"ch2-regulation","controller":"smc","params":{"k":8},"duration":1,"mode":"fast"})";
  const std::vector<std::string> badBodies = {
      R"({"scenario":5})", R"({"scenario":"ch2-regulation","duration":"x"})", R"({"scenario":"ch2-regulation","params":{"k":"a"}})",
      R"({"scenario":"ch2-regulation","params":[1,2]})", R"({"scenario":"ch2-regulation","seed":-1})",
      R"({"scenario":"ch2-regulation","mode":3})", R"({"scenario":"ch2-regulation","speed":"fast"})",
      R"({"scenario":"ch2-regulation","params":{"k":1e999}})", R"({"scenario":"ch2-regulation","params":{"k":-1}})",
      R"({"scenario":"ch2-regulation","params":{"lambda":0}})", R"({"scenario":"ch2-regulation","params":{"k":[1,2,3]}})",
      R"({"scenario":"ch2-regulation","params":{"k":[]}})", R"({"scenario":"ch2-regulation","params":{"D":[1,2]}})",
      R"({"scenario":"ch2-regulation","duration":-1})", R"({"scenario":"ch2-regulation","duration":1e9})",
      R"({"scenario":"ch2-regulation","speed":0})", R"({"scenario":"ch2-regulation","speed":1000})",
      R"({"scenario":"ch2-regulation","mode":"slow"})", R"({"scenario":"ch2-regulation","bogus":1})",
      R"({"scenario":"ch2-regulation","controller":null})", R"({"scenario":"ch2-regulation","params":{"k":[null,1]}})",
      R"({"scenario":"ch2-regulation","params":{"k":{"a":1}}})", R"({"scenario":"ch2-regulation","ideal":"yes"})",
      R"([1,2,3])", R"("text")", R"(null)", R"({})", R"({"controller":"smc"})", "\xff\xfe{}", R"({"scenario":"ch2-regulation",})"};
  const std::vector<std::string> badTargets = {
      "/api/runs/999999", "/api/runs/abc", "/api/runs/-1", "/api/runs/0", "/api/runs/" + fin + "/nothing",
      "/api/runs/999999/series", "/api/runs/" + fin + "/series?channels=zz", "/api/runs/" + fin + "/series?max_points=abc",
      "/api/runs/" + fin + "/series?max_points=1", "/api/runs/" + fin + "/series?from=x", "/api/runs?limit=-5",
      "/api/runs?limit=100000", "/api/runs?status=zzz", "/api/runs?offset=1.5", "/api/compare", "/api/compare?ids=1,x",
      "/api/compare?ids=999999", "/api/compare?ids=1,2,3,4,5,6,7,8,9", "/api/compare/other", "/api/%zz", "/api/runs%00",
      "/api/nothing", "/api", "/../../etc/passwd", "/%2e%2e/etc/passwd", "/nonexistent.js", "/api/runs/99999999999999999999",
      "/api/runs/" + fin + "/export.csv/x", "/a/./b", "/api/runs/1%2"};
  int answered = 0, closed = 0, total = 0;
  auto check = [&](const std::string& bytes, const std::string& what) {
    const std::string out = rawExchange(p, bytes);
    ++total;
    if (out.empty()) {
      ++closed;
      return;
    }
    ASSERT_EQ(out.rfind("HTTP/1.1 4", 0), 0u) << what << "\n--- request:\n" << bytes.substr(0, 300) << "\n--- answer:\n"
                                               << out.substr(0, 300);
    ++answered;
    const auto bodyAt = out.find("\r\n\r\n");
    if (bodyAt != std::string::npos && out.find("application/json") != std::string::npos) {
      const json j = json::parse(out.substr(bodyAt + 4), nullptr, false);
      EXPECT_TRUE(j.is_object() && j.contains("error") && j.contains("detail")) << what << ": " << out.substr(0, 300);
    }
  };
  for (int i = 0; i < 1100; ++i) {
    std::string bytes;
    switch (i % 14) {
      case 0: bytes = randText(1 + pick(300), pick(2) == 0); break;
      case 1: bytes = req("POST", "/api/runs", valid.substr(0, 1 + pick(valid.size() - 2))); break;
      case 2: bytes = req("POST", "/api/runs", badBodies[pick(badBodies.size())]); break;
      case 3:
        if (pick(2)) bytes = req("POST", "/api/conditions", badBodies[pick(badBodies.size())]);
        else bytes = req("POST", "/api/runs/" + fin + "/conditions", pick(2) ? R"({"params":{"k":-3}})" : R"({"scenario":"x"})");
        break;
      case 4: bytes = req(pick(3) == 0 ? "DELETE" : "GET", badTargets[pick(badTargets.size())], ""); break;
      case 5: {
        const std::vector<std::string> m = {"PUT", "FOO", "TRACE", "OPTIONS", "CONNECT"};
        const std::vector<std::string> t = {"/api/runs", "/api/health", "/api/scenarios", "/api/runs/" + fin};
        bytes = req(m[pick(m.size())], t[pick(t.size())], "");
        if (pick(2)) bytes = req("POST", "/api/health", "{}");
        break;
      }
      case 6: bytes = req("PATCH", "/api/runs/" + (pick(2) ? fin : std::string("424242")) + "/params", pick(2) ? R"({"k": 9})" : badBodies[pick(badBodies.size())]); break;
      case 7: bytes = req("POST", "/api/runs", "", "X-Big: " + std::string(9000 + pick(4000), 'h') + "\r\n"); break;
      case 8:
        bytes = "POST /api/runs HTTP/1.1\r\nHost: x\r\nContent-Length: " + std::to_string(70000 + pick(1 << 20)) + "\r\n\r\n" +
                std::string(pick(2000), '{');
        break;
      case 9: {
        const std::vector<std::string> h = {
            "GET /api/health HTTP/1.x\r\n\r\n", "GET /api/health HTTX/1.1\r\nHost: a\r\n\r\n", "GET\r\n\r\n",
            "GET /api/health HTTP/1.1\r\nBad Header\r\n\r\n", "GET /api/health HTTP/1.1\r\nX: a\x01b\r\n\r\n",
            "POST /api/runs HTTP/1.1\r\nContent-Length: abc\r\n\r\n", "POST /api/runs HTTP/1.1\r\nContent-Length: 5\r\nContent-Length: 6\r\n\r\nabcdef",
            "POST /api/runs HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\nzz\r\nabc\r\n0\r\n\r\n",
            "POST /api/runs HTTP/1.1\r\nContent-Length: 100\r\n\r\n{\"scenario\"", " /api/health HTTP/1.1\r\n\r\n",
            "GET  HTTP/1.1\r\n\r\n", "G\0ET /api/health HTTP/1.1\r\n\r\n"};
        bytes = h[pick(h.size())];
        break;
      }
      case 10: {
        const std::string ws = "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";
        if (pick(2)) bytes = "GET /ws/runs/" + std::to_string(500000 + pick(1000)) + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + ws + "\r\n";
        else bytes = "GET /ws/runs/" + fin + " HTTP/1.1\r\nHost: 127.0.0.1\r\nOrigin: http://evil.example\r\n" + ws + "\r\n";
        if (pick(3) == 0) bytes = "GET /ws/nothing HTTP/1.1\r\nHost: 127.0.0.1\r\n" + ws + "\r\n";
        break;
      }
      case 11: {
        // A valid body with one byte flipped to something random.
        std::string b = valid;
        b[pick(b.size())] = static_cast<char>(rng() & 0xff);
        const json j = json::parse(b, nullptr, false);
        if (!j.is_discarded() && j.is_object() && j.value("scenario", "") == "ch2-regulation" && j.size() == 5 &&
            j.contains("params") && j["params"].is_object() && j["params"].size() == 1 && j.value("mode", "") == "fast" &&
            j["params"].contains("k"))
          b = "{" + b;  // still valid: make it invalid
        bytes = req("POST", "/api/runs", b);
        break;
      }
      case 12: {
        std::string t = randText(1 + pick(20), false);
        std::replace(t.begin(), t.end(), '?', 'q');
        std::replace(t.begin(), t.end(), ' ', '_');
        bytes = req("GET", "/api/runs/x" + t, "");
        break;
      }
      case 13: bytes = req("POST", "/api/runs", "{\"scenario\":\"" + randText(1 + pick(40), false) + "\"}"); break;
    }
    check(bytes, "case " + std::to_string(i % 14) + " #" + std::to_string(i));
    if (HasFatalFailure()) return;
    ASSERT_TRUE(d.alive()) << "labd died at request " << i;
  }
  EXPECT_GE(total, 1000);
  EXPECT_EQ(answered + closed, total);
  EXPECT_GT(answered, 900);
  EXPECT_EQ(get(p, "/api/health").status, 200);
  EXPECT_EQ(get(p, "/api/runs").j()["total"], 1);  // no malformed request started a run
}
