// The route table: one row per endpoint, each reached only through the guard,
// and docs/api.md listing exactly the table.
#include "robustlab/server/api.hpp"
#include "robustlab/server/routes.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace {

namespace fs = std::filesystem;
using namespace rl::server;

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "rl-routes-XXXXXX").string();
    path = mkdtemp(tmpl.data());
  }
  ~TempDir() { fs::remove_all(path); }
};

// A concrete path for a pattern: {id} → 999999, {*path} → /index.html.
std::string samplePath(std::string_view pattern) {
  std::string out;
  std::size_t i = 0;
  while (i < pattern.size()) {
    if (pattern[i] == '{') {
      const auto j = pattern.find('}', i);
      const auto name = pattern.substr(i + 1, j - i - 1);
      out += name.front() == '*' ? "index.html" : "999999";
      i = j + 1;
    } else {
      out += pattern[i++];
    }
  }
  return out;
}

TEST(Routes, EachMethodAndPatternOnce) {
  std::set<std::string> seen;
  for (const auto& r : routes()) {
    EXPECT_TRUE(seen.insert(std::string(r.method) + " " + std::string(r.pattern)).second) << r.pattern;
    EXPECT_FALSE(r.doc.empty()) << r.pattern;
    EXPECT_NE(r.handler, nullptr) << r.pattern;
  }
}

TEST(Routes, RunScopedRoutesDeclareTheRunResource) {
  for (const auto& r : routes()) {
    if (std::string_view(r.pattern).starts_with("/api/runs/{id}")) {
      EXPECT_EQ(r.resource, Resource::run) << r.method << " " << r.pattern;
    }
  }
}

TEST(Routes, DocsListTheTable) {
  std::ifstream in(fs::path(ROBUSTLAB_SOURCE_DIR) / "docs" / "api.md");
  ASSERT_TRUE(in) << "docs/api.md";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::string begin = "<!-- routes:begin (generated: labd --print-routes) -->\n";
  const std::string end = "<!-- routes:end -->";
  const auto a = doc.find(begin), b = doc.find(end);
  ASSERT_NE(a, std::string::npos) << "docs/api.md has no route block";
  ASSERT_NE(b, std::string::npos);
  EXPECT_EQ(doc.substr(a + begin.size(), b - a - begin.size()), routesMarkdown())
      << "docs/api.md's route table differs from the code; regenerate it with build/bin/labd --print-routes";
}

class RouterTest : public ::testing::Test {
 protected:
  TempDir dir;
  rl::lab::ScenarioLibrary lib{rl::lab::defaultScenarioDir()};
  rl::db::Database db{dir.path / "t.db"};
  RunManager runs{db};
  Api api{lib, runs, db, {}};
};

TEST_F(RouterTest, EveryRoutePassesTheGuardWithItsAction) {
  for (const auto& r : routes()) {
    const Route* seen = nullptr;
    api.setGuard([&](ApiServices&, RouteContext& ctx) -> std::optional<Response> {
      seen = ctx.route;
      Response refused;
      refused.status = 418;
      return refused;
    });
    Request req;
    req.method = std::string(r.method);
    req.target = samplePath(r.pattern);
    const Response res = api.handle(req);
    EXPECT_EQ(res.status, 418) << r.method << " " << req.target << " did not go through the guard";
    EXPECT_EQ(seen, &r) << r.method << " " << req.target << " was routed to another row";
  }
}

TEST_F(RouterTest, UnknownPathIs404AndWrongMethodIs405WithTheAllowedOnes) {
  Request req;
  req.method = "GET";
  req.target = "/api/nope";
  EXPECT_EQ(api.handle(req).status, 404);
  req.method = "PUT";
  req.target = "/api/runs";
  const auto res = api.handle(req);
  EXPECT_EQ(res.status, 405);
  EXPECT_NE(res.body.find("\"GET\""), std::string::npos) << res.body;
  EXPECT_NE(res.body.find("\"POST\""), std::string::npos) << res.body;
  req.method = "GET";
  req.target = "/api/runs/12/nope";
  EXPECT_EQ(api.handle(req).status, 404);
}

}  // namespace
