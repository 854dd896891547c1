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
