// Studies over labd's API, over real sockets (issue 16): POST /api/studies
// runs a study in labd's study pool with its progress on /ws/studies/{id};
// the results read back over the API are those of the same study run by the
// study runner in this process (identical metrics); cancelling keeps the
// finished runs and sending the study again resumes it without redoing them;
// bad input gets errors that name what was wrong.
#include "labd_client.hpp"

#include "robustlab/db/database.hpp"
#include "robustlab/db/studies.hpp"
#include "robustlab/studies/runner.hpp"

#include <gtest/gtest.h>

#include <set>

using namespace labd_test;

namespace {

// 3 gain levels × 2 boundary gains × 2 plant samples = 12 runs of 1 s.
json smallStudy(const std::string& id) {
  return {{"id", id},
          {"title", "API round trip"},
          {"scenario", "ch2-regulation"},
          {"controller", "smc"},
          {"duration", 1.0},
          {"params", {{"lambda", 10}}},
          {"design",
           {{"sampling", "grid"},
            {"gains", {{"k", {{"min", 4}, {"max", 16}, {"steps", 3}}}, {"W", json::array({50, 100})}}},
            {"plants",
             {{"count", 2}, {"sampling", "random"}, {"seed", 3}, {"vary", {{"m2", {{"scale", {{"uniform", {0.8, 1.2}}}}}}}}}}}},
          {"objectives", json::array({{{"metric", "settling_time"}, {"joint", "max"}}})},
          {"constraints", {{"conditions", "all"}, {"divergence", false}}}};
}

// Long enough to be cancelled part-way (2000 runs of 3 s on one job).
json longStudy(const std::string& id) {
  json s = smallStudy(id);
  s["duration"] = 3.0;
  s["design"]["gains"] = {{"k", {{"min", 2}, {"max", 40}, {"steps", 40}}}, {"W", {{"min", 20}, {"max", 400}, {"steps", 50}}}};
  s["design"].erase("plants");
  return s;
}

// Every run of a study over the API, page by page.
std::vector<json> allRuns(unsigned short port, long long id, int page = 5) {
  std::vector<json> out;
  for (long long off = 0;; off += page) {
    auto r = get(port, "/api/studies/" + std::to_string(id) + "/runs?offset=" + std::to_string(off) +
                           "&limit=" + std::to_string(page));
    EXPECT_EQ(r.status, 200) << r.body;
    const json j = r.j();
    for (const auto& x : j["runs"]) out.push_back(x);
    if (static_cast<int>(j["runs"].size()) < page) break;
  }
  return out;
}

// Frames of /ws/studies/{id} until `until` holds for one (or the stream ends).
std::vector<json> framesUntil(WsClient& ws, const std::function<bool(const json&)>& until) {
  std::vector<json> out;
  for (json f = ws.next(std::chrono::seconds(120)); !f.is_null(); f = ws.next(std::chrono::seconds(120))) {
    out.push_back(f);
    if (until(f)) break;
  }
  return out;
}

}  // namespace

TEST(LabdStudies, RoundTripOverSocketMatchesTheRunner) {
  const auto dbPath = tempDb("studies-roundtrip");
  Labd d(dbPath);
  const auto p = d.port();
  const json spec = smallStudy("api-grid");

  auto posted = post(p, "/api/studies", spec);
  ASSERT_EQ(posted.status, 202) << posted.body;
  const long long id = posted.j()["id"].get<long long>();
  EXPECT_EQ(posted.j()["name"], "api-grid");
  EXPECT_EQ(posted.j()["total"], 12);
  EXPECT_EQ(posted.j()["stream"], "/ws/studies/" + std::to_string(id));

  // Progress over the WebSocket, ending with "end" (or only "end" when it finished before we listened).
  WsClient ws(p, "/ws/studies/" + std::to_string(id));
  const auto frames = ws.all(std::chrono::seconds(120));
  ASSERT_FALSE(frames.empty());
  long long last = -1;
  for (const auto& f : frames) {
    EXPECT_EQ(f["study"], id);
    EXPECT_EQ(f["total"], 12);
    EXPECT_GE(f["done"].get<long long>(), last) << "progress went backwards";
    last = f["done"].get<long long>();
  }
  EXPECT_EQ(frames.back()["type"], "end");
  EXPECT_EQ(frames.back()["status"], "complete") << frames.back().dump();
  EXPECT_EQ(frames.back()["done"], 12);

  auto one = get(p, "/api/studies/" + std::to_string(id));
  ASSERT_EQ(one.status, 200) << one.body;
  const json study = one.j();
  EXPECT_EQ(study["status"], "complete");
  EXPECT_EQ(study["done"], 12);
  EXPECT_EQ(study["spec"]["id"], "api-grid");
  EXPECT_TRUE(study["live"].is_null());
  EXPECT_EQ(study["tally"]["runs"], 12);

  const auto runs = allRuns(p, id);
  ASSERT_EQ(runs.size(), 12u);
  long long feasible = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    EXPECT_EQ(runs[i]["index"], static_cast<long long>(i));
    feasible += runs[i]["feasible"].get<bool>() ? 1 : 0;
  }
  EXPECT_EQ(study["tally"]["feasible"], feasible);
  EXPECT_EQ(study["tally"]["infeasible"], 12 - feasible);
  // The best runs: feasible, by objective.
  for (std::size_t i = 1; i < study["best"].size(); ++i)
    EXPECT_LE(study["best"][i - 1]["objective"].get<double>(), study["best"][i]["objective"].get<double>());
  EXPECT_EQ(study["best"].size(), static_cast<std::size_t>(std::min<long long>(feasible, 5)));

  // The same study run by the runner here: identical runs.
  {
    const rl::lab::ScenarioLibrary lib;
    const auto local = tempDb("studies-roundtrip-local");
    rl::db::Database db(local.string());
    const auto parsed = rl::studies::parseStudy(spec, lib);
    rl::studies::RunnerOptions opt;
    opt.jobs = 2;
    const auto result = rl::studies::runStudy(parsed, lib, db, opt);
    ASSERT_TRUE(result.complete);
    rl::db::StudyStore store(db);
    const auto mine = store.runs(result.studyId);
    ASSERT_EQ(mine.size(), runs.size());
    for (std::size_t i = 0; i < mine.size(); ++i) {
      EXPECT_EQ(runs[i]["metrics"], mine[i].metrics) << "run " << i;
      EXPECT_EQ(runs[i]["params"], mine[i].params) << "run " << i;
      EXPECT_EQ(runs[i]["plant_values"], mine[i].plantValues) << "run " << i;
      EXPECT_EQ(runs[i]["feasible"], mine[i].feasible) << "run " << i;
    }
  }

  // One run, with the whole gain set it ran with (for "use these gains").
  auto r3 = get(p, "/api/studies/" + std::to_string(id) + "/runs/3");
  ASSERT_EQ(r3.status, 200) << r3.body;
  const json g = r3.j()["gains"];
  ASSERT_TRUE(g.is_object()) << r3.body;
  EXPECT_EQ(g["k"], json::array({runs[3]["params"]["k"], runs[3]["params"]["k"]})) << r3.body;
  EXPECT_EQ(g["W"], json::array({runs[3]["params"]["W"], runs[3]["params"]["W"]})) << r3.body;
  EXPECT_EQ(g["lambda"], json::array({10.0, 10.0})) << r3.body;
  EXPECT_EQ(r3.j()["duration"], 1.0);
  EXPECT_EQ(r3.j()["scenario"], "ch2-regulation");
  EXPECT_EQ(r3.j()["metrics"], runs[3]["metrics"]);
  EXPECT_EQ(get(p, "/api/studies/" + std::to_string(id) + "/runs/12").status, 404);
  EXPECT_EQ(get(p, "/api/studies/" + std::to_string(id) + "/runs/x").status, 404);

  // Listing and exports.
  auto list = get(p, "/api/studies");
  ASSERT_EQ(list.status, 200);
  ASSERT_EQ(list.j().size(), 1u);
  EXPECT_EQ(list.j()[0]["id"], id);
  EXPECT_FALSE(list.j()[0].contains("spec"));
  auto csv = get(p, "/api/studies/" + std::to_string(id) + "/export.csv");
  EXPECT_EQ(csv.status, 200);
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), 13) << csv.body.substr(0, 300);
  auto exported = get(p, "/api/studies/" + std::to_string(id) + "/export.json");
  EXPECT_EQ(exported.status, 200);
  EXPECT_EQ(exported.j()["runs"].size(), 12u);

  // A stored study's stream: its state, then the end.
  WsClient again(p, "/ws/studies/" + std::to_string(id));
  const auto stored = again.all(std::chrono::seconds(30));
  ASSERT_EQ(stored.size(), 1u);
  EXPECT_EQ(stored[0]["type"], "end");
  EXPECT_EQ(stored[0]["status"], "complete");

  // Sending the finished study again changes nothing: every run is stored.
  auto resent = post(p, "/api/studies", spec);
  ASSERT_EQ(resent.status, 202) << resent.body;
  EXPECT_EQ(resent.j()["id"], id);
  WsClient third(p, "/ws/studies/" + std::to_string(id));
  const auto f3 = third.all(std::chrono::seconds(60));
  ASSERT_FALSE(f3.empty());
  EXPECT_EQ(f3.back()["status"], "complete");
  EXPECT_EQ(f3.back()["ran"].get<long long>(), 0) << f3.back().dump();
}

TEST(LabdStudies, BadInputIsNamed) {
  Labd d(tempDb("studies-errors"));
  const auto p = d.port();
  json bad = smallStudy("bad");
  bad["controller"] = "nope";
  auto r = post(p, "/api/studies", bad);
  EXPECT_EQ(r.status, 400) << r.body;
  EXPECT_NE(r.j()["detail"].get<std::string>().find("nope"), std::string::npos) << r.body;

  json badGain = smallStudy("bad-gain");
  badGain["design"]["gains"]["kk"] = json::array({1, 2});
  r = post(p, "/api/studies", badGain);
  EXPECT_EQ(r.status, 400) << r.body;
  EXPECT_NE(r.body.find("kk"), std::string::npos) << r.body;

  r = request(p, http::verb::post, "/api/studies", "{\"id\":");
  EXPECT_EQ(r.status, 400);
  EXPECT_EQ(r.j()["error"], "bad_json");
  r = post(p, "/api/studies?replace=maybe", smallStudy("x"));
  EXPECT_EQ(r.status, 400) << r.body;
  EXPECT_EQ(r.j()["error"], "wrong_type");

  EXPECT_EQ(get(p, "/api/studies/999").status, 404);
  EXPECT_EQ(get(p, "/api/studies/999/runs").status, 404);
  EXPECT_EQ(post(p, "/api/studies/999/cancel", json::object()).status, 404);
  EXPECT_EQ(get(p, "/ws/studies/1").status, 426);
  EXPECT_THROW(WsClient(p, "/ws/studies/999"), std::exception);

  // Same id, another definition: refused, unless replace.
  auto first = post(p, "/api/studies", smallStudy("same"));
  ASSERT_EQ(first.status, 202) << first.body;
  const long long id = first.j()["id"].get<long long>();
  { WsClient(p, "/ws/studies/" + std::to_string(id)).all(); }
  json changed = smallStudy("same");
  changed["duration"] = 0.5;
  r = post(p, "/api/studies", changed);
  EXPECT_EQ(r.status, 409) << r.body;
  EXPECT_NE(r.body.find("replace=true"), std::string::npos) << r.body;
  EXPECT_EQ(post(p, "/api/studies/" + std::to_string(id) + "/cancel", json::object()).status, 409);
  r = post(p, "/api/studies?replace=true", changed);
  ASSERT_EQ(r.status, 202) << r.body;
  const long long id2 = r.j()["id"].get<long long>();
  { WsClient(p, "/ws/studies/" + std::to_string(id2)).all(); }
  EXPECT_EQ(get(p, "/api/studies/" + std::to_string(id)).status, 404) << "the replaced study is gone";
  EXPECT_EQ(get(p, "/api/studies/" + std::to_string(id2)).j()["status"], "complete");
  EXPECT_EQ(request(p, http::verb::delete_, "/api/studies/" + std::to_string(id2)).status, 204);
  EXPECT_EQ(get(p, "/api/studies/" + std::to_string(id2)).status, 404);
}

TEST(LabdStudies, CancelKeepsFinishedRunsAndSendingAgainResumes) {
  const auto dbPath = tempDb("studies-cancel");
  Labd d(dbPath);
  const auto p = d.port();
  const json spec = longStudy("api-long");
  auto posted = post(p, "/api/studies?jobs=1", spec);
  ASSERT_EQ(posted.status, 202) << posted.body;
  const long long id = posted.j()["id"].get<long long>();
  const long long total = posted.j()["total"].get<long long>();
  ASSERT_EQ(total, 2000);

  WsClient ws(p, "/ws/studies/" + std::to_string(id));
  auto first = framesUntil(ws, [](const json& f) { return f["done"].get<long long>() > 0 || f["type"] == "end"; });
  ASSERT_FALSE(first.empty());
  ASSERT_EQ(first.back()["type"], "progress") << "the study ended before it could be cancelled: " << first.back().dump();
  EXPECT_EQ(first.back()["status"], "running");
  EXPECT_EQ(first.back()["jobs"], 1);
  // A second one of the same id while it runs: refused.
  EXPECT_EQ(post(p, "/api/studies", spec).status, 409);
  auto cancel = post(p, "/api/studies/" + std::to_string(id) + "/cancel", json::object());
  EXPECT_EQ(cancel.status, 202) << cancel.body;
  auto rest = framesUntil(ws, [](const json& f) { return f["type"] == "end"; });
  ASSERT_FALSE(rest.empty());
  const json end = rest.back();
  EXPECT_EQ(end["type"], "end");
  EXPECT_EQ(end["status"], "interrupted") << end.dump();
  const long long kept = end["done"].get<long long>();
  EXPECT_GT(kept, 0);
  EXPECT_LT(kept, total);
  auto one = get(p, "/api/studies/" + std::to_string(id)).j();
  EXPECT_EQ(one["status"], "interrupted");
  EXPECT_EQ(one["done"], kept);

  // Sent again: it resumes where it stopped and runs only what was missing.
  auto resumed = post(p, "/api/studies", spec);
  ASSERT_EQ(resumed.status, 202) << resumed.body;
  EXPECT_EQ(resumed.j()["id"], id);
  WsClient ws2(p, "/ws/studies/" + std::to_string(id));
  auto frames = framesUntil(ws2, [](const json& f) { return f["type"] == "end"; });
  ASSERT_FALSE(frames.empty());
  for (const auto& f : frames) EXPECT_GE(f["done"].get<long long>(), kept) << f.dump();
  EXPECT_EQ(frames.back()["status"], "complete") << frames.back().dump();
  EXPECT_EQ(frames.back()["done"], total);
  EXPECT_LE(frames.back()["ran"].get<long long>(), total - kept) << "runs already stored were run again";
  d.terminate();

  // Every run stored once.
  rl::db::Database db(dbPath.string());
  rl::db::StudyStore store(db);
  const auto idx = store.doneIndices(id);
  EXPECT_EQ(static_cast<long long>(idx.size()), total);
  EXPECT_EQ(std::set<long long>(idx.begin(), idx.end()).size(), idx.size());
}

TEST(LabdStudies, StoppingLabdInterruptsAndARestartResumes) {
  const auto dbPath = tempDb("studies-restart");
  long long id = 0, kept = 0;
  const json spec = longStudy("api-restart");
  {
    Labd d(dbPath);
    auto posted = post(d.port(), "/api/studies?jobs=1", spec);
    ASSERT_EQ(posted.status, 202) << posted.body;
    id = posted.j()["id"].get<long long>();
    WsClient ws(d.port(), "/ws/studies/" + std::to_string(id));
    auto first = framesUntil(ws, [](const json& f) { return f["done"].get<long long>() > 0 || f["type"] == "end"; });
    ASSERT_EQ(first.back()["type"], "progress") << first.back().dump();
    EXPECT_EQ(d.terminate(), 0) << "labd stops cleanly with a study running";
  }
  Labd d(dbPath);
  auto one = get(d.port(), "/api/studies/" + std::to_string(id)).j();
  EXPECT_EQ(one["status"], "interrupted") << one.dump();
  kept = one["done"].get<long long>();
  EXPECT_GT(kept, 0);
  EXPECT_LT(kept, 2000);
  // A stream of a study that is not running: its state and the end.
  auto frames = WsClient(d.port(), "/ws/studies/" + std::to_string(id)).all(std::chrono::seconds(30));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0]["status"], "interrupted");
  // Resumed by sending it again.
  auto resumed = post(d.port(), "/api/studies", spec);
  ASSERT_EQ(resumed.status, 202) << resumed.body;
  WsClient ws(d.port(), "/ws/studies/" + std::to_string(id));
  auto rest = framesUntil(ws, [kept](const json& f) { return f["done"].get<long long>() > kept || f["type"] == "end"; });
  ASSERT_FALSE(rest.empty());
  EXPECT_GE(rest.front()["done"].get<long long>(), kept);
  EXPECT_EQ(post(d.port(), "/api/studies/" + std::to_string(id) + "/cancel", json::object()).status, 202);
}
