// labd's history endpoints over a real socket: tags and notes on runs survive a
// restart, the run list sorts by any metric and searches by controller, tag and
// gain; robot descriptions are served for the dashboard's 3D view.
#include "labd_client.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace labd_test;

namespace {

long long fastRun(unsigned short port, const std::string& controller, json params) {
  json body = {{"scenario", "ch2-regulation"}, {"controller", controller}, {"mode", "fast"}, {"duration", 1.0}, {"params", params}};
  const auto r = post(port, "/api/runs", body);
  EXPECT_EQ(r.status, 201) << r.body;
  const long long id = r.j().value("id", 0LL);
  for (int i = 0; i < 1000; ++i) {
    if (get(port, "/api/runs/" + std::to_string(id)).j().value("stored", false)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return id;
}

Reply put(unsigned short port, const std::string& target, const json& body) {
  return request(port, http::verb::put, target, body.dump());
}

std::vector<long long> idsOf(const json& page) {
  std::vector<long long> out;
  for (const auto& r : page["runs"]) out.push_back(r["id"].get<long long>());
  return out;
}

}  // namespace

TEST(LabdHistory, TagsNotesSortAndSearch) {
  const auto db = tempDb("history");
  long long a = 0, b = 0, c = 0;
  {
    Labd d(db);
    const auto p = d.port();
    a = fastRun(p, "smc", {{"k", 2.0}});
    b = fastRun(p, "smc", {{"k", 20.0}});
    c = fastRun(p, "ibsmc", json::object());

    // Tags and notes round trip, validated.
    const auto t = put(p, "/api/runs/" + std::to_string(a) + "/annotations", {{"tags", {"tuned", "week 3", "tuned"}}, {"notes", "k too low"}});
    ASSERT_EQ(t.status, 200) << t.body;
    EXPECT_EQ(t.j()["tags"], json({"tuned", "week 3"}));
    EXPECT_EQ(t.j()["notes"], "k too low");
    EXPECT_EQ(put(p, "/api/runs/" + std::to_string(a) + "/annotations", {{"tags", {"<script>"}}}).j()["error"], "bad_request");
    EXPECT_EQ(put(p, "/api/runs/" + std::to_string(a) + "/annotations", {{"notes", std::string(5000, 'x')}}).status, 400);
    EXPECT_EQ(put(p, "/api/runs/" + std::to_string(a) + "/annotations", {{"colour", "red"}}).j()["error"], "bad_request");
    EXPECT_EQ(put(p, "/api/runs/99999/annotations", {{"notes", "x"}}).status, 404);
    // notes only: the tags stay
    EXPECT_EQ(put(p, "/api/runs/" + std::to_string(b) + "/annotations", {{"notes", "stiff"}}).j()["tags"], json::array());

    // Sort by a metric: rmse of the two SMC runs, smaller first by default; descending on request.
    const json byRmse = get(p, "/api/history?sort=rmse&controller=smc").j();
    ASSERT_EQ(byRmse["total"], 2);
    const auto rm = [&](const json& r) { return r["metrics"]["rmse"][0].get<double>(); };
    const auto& rs = byRmse["runs"];
    EXPECT_LE(std::max(std::abs(rm(rs[0])), 0.0), std::abs(rm(rs[1])) + 1e-300);
    const json desc = get(p, "/api/history?sort=rmse&controller=smc&order=desc").j();
    EXPECT_EQ(idsOf(desc), std::vector<long long>({idsOf(byRmse)[1], idsOf(byRmse)[0]}));
    // rows carry the metric columns per joint, the starting gains, tags and notes
    EXPECT_EQ(rs[0]["metrics"]["rmse"].size(), 2u);
    EXPECT_TRUE(rs[0]["params"].contains("k"));

    // Search by gain, by tag, by word.
    EXPECT_EQ(idsOf(get(p, "/api/history?q=k>10").j()), std::vector<long long>({b}));
    EXPECT_EQ(idsOf(get(p, "/api/history?q=k=2").j()), std::vector<long long>({a}));
    EXPECT_EQ(idsOf(get(p, "/api/history?tag=tuned").j()), std::vector<long long>({a}));
    EXPECT_EQ(idsOf(get(p, "/api/history?q=ibsmc").j()), std::vector<long long>({c}));
    EXPECT_EQ(idsOf(get(p, "/api/history?q=stiff").j()), std::vector<long long>({b}));
    EXPECT_EQ(get(p, "/api/history?q=k%3E%3Etwo").j()["error"], "bad_request");
    EXPECT_EQ(get(p, "/api/history?sort=DROP%20TABLE").status, 400);
    EXPECT_EQ(get(p, "/api/history?order=up").status, 400);

    // The robot description for the 3D view.
    const auto urdf = get(p, "/api/robots/cool_arm");
    EXPECT_EQ(urdf.status, 200);
    EXPECT_NE(urdf.body.find("<robot"), std::string::npos);
    EXPECT_NE(urdf.contentType.find("xml"), std::string::npos);
    const auto none = get(p, "/api/robots/nope");
    EXPECT_EQ(none.status, 404);
    EXPECT_NE(none.j()["allowed"].dump().find("cool_arm"), std::string::npos);
    EXPECT_EQ(get(p, "/api/robots/..%2F..%2Fetc%2Fpasswd").status, 404);

    // Deleting a run drops its annotations with it.
    EXPECT_EQ(request(p, http::verb::delete_, "/api/runs/" + std::to_string(c)).status, 204);
    EXPECT_EQ(get(p, "/api/history").j()["total"], 2);
  }
  // Annotations survive a restart.
  Labd d(db);
  const json again = get(d.port(), "/api/runs/" + std::to_string(a) + "/annotations").j();
  EXPECT_EQ(again["tags"], json({"tuned", "week 3"}));
  EXPECT_EQ(again["notes"], "k too low");
}

// A task-space run as the dashboard reads it back: the variant and the ideal flag it was
// started with (so that "Run again" repeats it), its axes' metrics in m and N next to the
// joints' in rad and N·m — live and after storage, and after a restart — and history rows
// that say what each metric entry is measured in.
TEST(LabdHistory, TaskSpaceRunKeepsVariantIdealAndUnits) {
  const auto db = tempDb("task");
  long long id = 0;
  auto check = [&](const json& d) {
    EXPECT_EQ(d["variant"], "constant_c2");
    EXPECT_EQ(d["ideal"], true);
    EXPECT_EQ(d["params"]["variable_c2"], json({0.0}));
    ASSERT_TRUE(d["metrics"].is_array()) << d.dump();
    ASSERT_EQ(d["metrics"].size(), 6u) << d["metrics"].dump();
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(d["metrics"][i]["space"], "joint");
      EXPECT_EQ(d["metrics"][i]["unit"], "rad");
      EXPECT_EQ(d["metrics"][i]["effort_unit"], "N·m");
    }
    const std::vector<std::string> axes = {"x", "y", "z"};
    for (int i = 3; i < 6; ++i) {
      EXPECT_EQ(d["metrics"][i]["name"], axes[i - 3]);
      EXPECT_EQ(d["metrics"][i]["space"], "task");
      EXPECT_EQ(d["metrics"][i]["unit"], "m");
      EXPECT_EQ(d["metrics"][i]["effort_unit"], "N");
      EXPECT_TRUE(d["metrics"][i]["metrics"]["rmse"].is_number()) << d["metrics"][i].dump();
    }
  };
  {
    Labd d(db);
    const auto p = d.port();
    const json body = {{"scenario", "ch3-impedance"}, {"variant", "constant_c2"}, {"ideal", true}, {"mode", "fast"}, {"duration", 0.05}};
    const auto r = post(p, "/api/runs", body);
    ASSERT_EQ(r.status, 201) << r.body;
    id = r.j()["id"].get<long long>();
    EXPECT_EQ(get(p, "/api/runs/" + std::to_string(id)).j()["variant"], "constant_c2");
    json detail;
    for (int i = 0; i < 3000; ++i) {
      detail = get(p, "/api/runs/" + std::to_string(id)).j();
      if (detail.value("stored", false)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ASSERT_TRUE(detail.value("stored", false)) << detail.dump();
    check(detail);
    const json h = get(p, "/api/history?scenario=ch3-impedance&sort=u_max&space=task&unit=m").j();
    ASSERT_EQ(h["runs"].size(), 1u) << h.dump();
    const json& row = h["runs"][0];
    EXPECT_EQ(row["variant"], "constant_c2");
    EXPECT_EQ(row["ideal"], true);
    ASSERT_EQ(row["entries"].size(), 6u);
    EXPECT_EQ(row["entries"][5], json({{"name", "z"}, {"space", "task"}, {"unit", "m"}, {"effort_unit", "N"}}));
    EXPECT_EQ(row["entries"][0]["unit"], "rad");
    EXPECT_EQ(row["metrics"]["u_max"].size(), 6u);
    EXPECT_EQ(get(p, "/api/history?space=cartesian").j()["error"], "bad_request");
  }
  Labd d(db);
  check(get(d.port(), "/api/runs/" + std::to_string(id)).j());
}
