// The permission table over real sockets: EVERY route of the route table ×
// every role (admin, instructor, three students in two classes, an observer,
// anonymous) × every relation to the resource (own run, a classmate's run,
// another class's run, a shared run; a user, a token, a slot), each answered
// by labd as the issue's table says: allowed requests are never refused by the
// guard, refused ones get 401 (anonymous) or 403 — 0 cross-user access. The
// expectation below is written from the issue's table, independently of
// server/src/permissions.cpp.
#include "auth_client.hpp"
#include "labd_hardware.hpp"

#include "robustlab/db/bookings.hpp"
#include "robustlab/db/sessions.hpp"
#include "robustlab/server/routes.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>

using namespace labd_test;
using rl::db::Role;
using rl::server::Action;
using rl::server::Resource;

namespace {

enum Who { admin, teach, alice, bob, carol, olga, anon };
const char* kNames[] = {"root", "teach", "alice", "bob", "carol", "olga", "anonymous"};

// Relations of an asker to a resource, as the issue words them.
struct Rel {
  bool own = false, cls = false, shared = false;
};

// The issue's table ("Who may do what"), restated for the test.
bool expected(Action a, Who w, const Rel* r) {
  auto any = [&](bool admin_, bool teach_, bool student_, bool observer_) {
    switch (w) {
      case admin: return admin_;
      case teach: return teach_;
      case alice:
      case bob:
      case carol: return student_;
      case olga: return observer_;
      case anon: return false;
    }
    return false;
  };
  const bool own = r ? r->own : true, cls = r ? r->cls : true, shr = r ? r->shared : true;
  switch (a) {
    case Action::public_: return true;
    case Action::catalogue: return any(true, true, true, true);
    case Action::start_run: return any(true, true, true, false);
    case Action::read_run: return any(true, own || cls || shr, own || shr, shr);
    case Action::control_run:
    case Action::delete_run:
    case Action::share_run: return any(true, own || cls, own, false);
    case Action::start_hardware: return any(true, true, true, false);  // the slot conditions: separate test
    case Action::read_hardware:
    case Action::watch_camera:
    case Action::read_bookings: return any(true, true, true, true);
    case Action::estop: return any(true, true, false, false);  // nobody watches the arm here
    case Action::book_hardware: return any(true, own || cls, own, false);
    case Action::manage_slots: return any(true, true, false, false);
    case Action::own_account: return any(true, own, own, own);
    case Action::manage_users: return any(true, cls, false, false);
    case Action::manage_classes: return any(true, false, false, false);
    case Action::read_audit: return any(true, true, false, false);
    case Action::submit_exercise: return any(true, true, own, false);
    case Action::grade_exercise: return any(true, cls, false, false);
    case Action::run_study: return any(true, true, false, false);
    case Action::read_study: return any(true, true, true, true);
  }
  return false;
}

// A refusal by the permission table (the guard or a handler's require).
bool refused(const AuthReply& r) {
  return (r.status == 401 && r.error() == "unauthorized") || (r.status == 403 && r.error() == "forbidden");
}

class Walk : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    db_ = new std::filesystem::path(tempDb("permissions"));
    makeUsers(*db_, {{"root", Role::admin, ""},
                     {"teach", Role::instructor, "c1"},
                     {"alice", Role::student, "c1"},
                     {"bob", Role::student, "c1"},
                     {"carol", Role::student, "c2"},
                     {"olga", Role::observer, "c1"},
                     {"vic", Role::student, "c1"}});
    labd_ = new Labd(*db_);
    for (int w = admin; w < anon; ++w) {
      creds_[w].cookie = signIn(labd_->port(), kNames[w], "password-123");
      spare_[w].cookie = signIn(labd_->port(), kNames[w], "password-123");
      ASSERT_FALSE(creds_[w].cookie.empty()) << kNames[w];
    }
  }
  static void TearDownTestSuite() {
    delete labd_;
    delete db_;
  }
  unsigned short port() const { return labd_->port(); }

  long long startRun(Who owner, bool shared = false) {
    auto r = send(port(), "POST", "/api/runs", creds_[owner],
                  json{{"scenario", "ch2-regulation"}, {"mode", "fast"}, {"duration", 0.2}, {"shared", shared}}.dump());
    EXPECT_EQ(r.status, 201) << r.body;
    return r.j().value("id", 0LL);
  }
  long long newSlot(bool bookedByAlice) {
    const double t = 1'900'000'000 + 7200.0 * slotCounter_++;
    auto r = send(port(), "POST", "/api/slots", creds_[admin],
                  json{{"from", rl::db::isoFromUnix(t)}, {"to", rl::db::isoFromUnix(t + 1800)}, {"length_minutes", 30}}.dump());
    EXPECT_EQ(r.status, 201) << r.body;
    const long long id = r.j()["slots"][0]["id"].get<long long>();
    if (bookedByAlice) {
      // Alice may hold two at once: cancel her earlier ones first.
      for (long long old : aliceSlots_) send(port(), "DELETE", "/api/slots/" + std::to_string(old) + "/booking", creds_[admin]);
      aliceSlots_.clear();
      auto b = send(port(), "POST", "/api/slots/" + std::to_string(id) + "/booking", creds_[alice]);
      EXPECT_EQ(b.status, 200) << b.body;
      aliceSlots_.push_back(id);
    }
    return id;
  }

  static std::filesystem::path* db_;
  static Labd* labd_;
  static Creds creds_[7], spare_[7];
  int slotCounter_ = 0;
  std::vector<long long> aliceSlots_;
};

std::filesystem::path* Walk::db_ = nullptr;
Labd* Walk::labd_ = nullptr;
Creds Walk::creds_[7];
Creds Walk::spare_[7];

std::string fill(std::string_view pattern, const std::string& value) {
  std::string out(pattern);
  for (const char* p : {"{id}", "{name}"})
    if (auto at = out.find(p); at != std::string::npos) out.replace(at, std::string(p).size(), value);
  if (auto at = out.find("{*path}"); at != std::string::npos) out.replace(at, 7, "index.html");
  return out;
}

std::string bodyFor(const rl::server::Route& r, int n) {
  const std::string m(r.method), p(r.pattern);
  if (m == "POST" && p == "/api/conditions") return json{{"scenario", "ch2-regulation"}}.dump();
  if (m == "POST" && p == "/api/runs") return json{{"scenario", "ch2-regulation"}, {"mode", "fast"}, {"duration", 0.2}}.dump();
  if (m == "PATCH" && p == "/api/runs/{id}/params") return json{{"k", 5}}.dump();
  if (m == "POST" && p == "/api/login") return json{{"user", "nobody"}, {"password", "wrong-password"}}.dump();
  if (m == "POST" && p == "/api/me/password") return json{{"old", "not-my-password"}, {"new", "another-pass-1"}}.dump();
  if (m == "POST" && p == "/api/tokens") return json{{"name", "walk"}}.dump();
  if (m == "POST" && p == "/api/users")
    return json{{"name", "new" + std::to_string(n)}, {"role", "student"}, {"class", "c1"}}.dump();
  if (m == "PATCH" && p == "/api/users/{name}") return json{{"display_name", "Vic"}}.dump();
  if (m == "POST" && p == "/api/users/{name}/password") return json{{"password", "password-123"}}.dump();
  if (m == "POST" && p == "/api/classes") return json{{"name", "k" + std::to_string(n)}}.dump();
  if (m == "POST" && p == "/api/slots") {
    const double t = 2'000'000'000 + 7200.0 * n;
    return json{{"from", rl::db::isoFromUnix(t)}, {"to", rl::db::isoFromUnix(t + 1800)}, {"length_minutes", 30}}.dump();
  }
  return "";
}

TEST_F(Walk, EveryRouteTimesEveryRoleAndRelation) {
  // The runs of the walk: alice's, bob's (alice's classmate), carol's shared
  // and carol's private one (another class).
  struct RunTarget {
    const char* label;
    Who owner;
    bool shared;
    long long id = 0;
  };
  std::vector<RunTarget> runTargets = {{"alice's", alice, false}, {"bob's", bob, false}, {"carol's shared", carol, true},
                                       {"carol's private", carol, false}};
  for (auto& t : runTargets) t.id = startRun(t.owner, t.shared);
  const std::string aliceToken = send(port(), "POST", "/api/tokens", creds_[alice], json{{"name", "t"}}.dump()).j()["token"];
  auto className = [](Who w) -> std::string {
    switch (w) {
      case teach: case alice: case bob: case olga: return "c1";
      case carol: return "c2";
      default: return "";
    }
  };
  auto relTo = [&](Who w, Who owner, bool shared) {
    Rel r;
    r.own = w == owner;
    r.cls = !className(w).empty() && className(w) == className(owner);
    r.shared = shared;
    return r;
  };

  int checked = 0, allowedCount = 0, refusedCount = 0, n = 0;
  std::set<std::string> covered;
  for (const auto& route : rl::server::routes()) {
    const std::string method(route.method), pattern(route.pattern);
    for (int wi = admin; wi <= anon; ++wi) {
      const Who w = static_cast<Who>(wi);
      Creds c = w == anon ? Creds{} : creds_[w];
      if (pattern == "/api/logout" && w != anon) c = spare_[w];
      struct Case {
        std::string target, what;
        std::optional<Rel> rel;
      };
      std::vector<Case> cases;
      switch (route.resource) {
        case Resource::run:
          for (auto& t : runTargets) {
            long long id = t.id;
            if (method == "DELETE") id = startRun(t.owner, t.shared);  // a fresh run to delete
            cases.push_back({fill(pattern, std::to_string(id)), t.label, relTo(w, t.owner, t.shared)});
          }
          break;
        case Resource::user: {
          std::string name = "vic";
          if (method == "DELETE") {
            name = "gone" + std::to_string(++n);
            auto r = send(port(), "POST", "/api/users", creds_[admin],
                          json{{"name", name}, {"role", "student"}, {"class", "c1"}, {"password", "password-123"}}.dump());
            ASSERT_EQ(r.status, 201) << r.body;
          }
          cases.push_back({fill(pattern, name), "a c1 student", relTo(w, alice, false)});  // vic: like alice, not w
          cases.back().rel->own = false;
          break;
        }
        case Resource::token: {
          auto r = send(port(), "POST", "/api/tokens", creds_[alice], json{{"name", "walk"}}.dump());
          ASSERT_EQ(r.status, 201) << r.body;
          cases.push_back({fill(pattern, std::to_string(r.j()["id"].get<long long>())), "alice's token",
                           relTo(w, alice, false)});
          cases.back().rel->cls = false;  // tokens have no class
          break;
        }
        case Resource::slot:
          cases.push_back({fill(pattern, std::to_string(newSlot(true))), "alice's slot", relTo(w, alice, false)});
          break;
        case Resource::none: {
          std::string target = fill(pattern, "cool_arm");
          if (pattern == "/api/slots/{id}/booking") target = fill(pattern, std::to_string(newSlot(false)));
          if (pattern == "/api/compare" || pattern == "/api/compare/report.html")
            target += "?ids=" + std::to_string(runTargets[0].id);  // alice's: refused for others by the handler
          cases.push_back({target, "-", std::nullopt});
          if (pattern == "/api/compare" || pattern == "/api/compare/report.html") cases.back().rel = relTo(w, alice, false);
          break;
        }
      }
      for (const auto& cs : cases) {
        const AuthReply r = send(port(), method, cs.target, c, bodyFor(route, ++n));
        const Action action = route.action;
        const bool want = expected(action, w, cs.rel ? &*cs.rel : nullptr);
        ++checked;
        covered.insert(method + " " + pattern);
        if (want) {
          ++allowedCount;
          EXPECT_FALSE(refused(r)) << kNames[w] << " " << method << " " << cs.target << " (" << cs.what
                                   << ") was refused: " << r.status << " " << r.body;
          EXPECT_LT(r.status, 500) << kNames[w] << " " << method << " " << cs.target << ": " << r.body;
        } else {
          ++refusedCount;
          EXPECT_TRUE(refused(r)) << kNames[w] << " " << method << " " << cs.target << " (" << cs.what
                                  << ") was NOT refused: " << r.status << " " << r.body;
          EXPECT_EQ(r.status, w == anon ? 401 : 403) << kNames[w] << " " << method << " " << cs.target << ": " << r.body;
        }
      }
    }
  }
  EXPECT_EQ(covered.size(), rl::server::routes().size()) << "every route walked";
  EXPECT_GT(allowedCount, 100);
  EXPECT_GT(refusedCount, 100);
  std::cout << "walked " << checked << " requests over " << covered.size() << " routes: " << allowedCount << " allowed, "
            << refusedCount << " refused\n";
  EXPECT_TRUE(labd_->alive());
}

TEST_F(Walk, WebSocketUpgradesFollowTheTable) {
  const long long a = startRun(alice), b = startRun(bob), c = startRun(carol, true);
  const Creds aliceToken{"", send(port(), "POST", "/api/tokens", creds_[alice], json{{"name", "ws"}}.dump()).j()["token"]};
  auto ws = [&](long long id) { return "/ws/runs/" + std::to_string(id); };
  EXPECT_EQ(upgradeStatus(port(), ws(a), creds_[alice]), 101);
  EXPECT_EQ(upgradeStatus(port(), ws(a), aliceToken), 101) << "the same token as for HTTP";
  EXPECT_EQ(upgradeStatus(port(), ws(b), creds_[alice]), 403) << "a classmate's run";
  EXPECT_EQ(upgradeStatus(port(), ws(b), aliceToken), 403);
  EXPECT_EQ(upgradeStatus(port(), ws(c), creds_[alice]), 101) << "a shared run";
  EXPECT_EQ(upgradeStatus(port(), ws(a), {}), 401) << "anonymous";
  EXPECT_EQ(upgradeStatus(port(), ws(a), Creds{"rl_session=forged", ""}), 401);
  EXPECT_EQ(upgradeStatus(port(), ws(a), creds_[teach]), 101) << "their class";
  EXPECT_EQ(upgradeStatus(port(), ws(a), creds_[olga]), 403) << "observers: shared only";
  EXPECT_EQ(upgradeStatus(port(), ws(c), creds_[olga]), 101);
  EXPECT_EQ(upgradeStatus(port(), ws(999999), creds_[admin]), 404);
}

TEST_F(Walk, ListingsShowOnlyWhatTheAskerMayRead) {
  const long long a = startRun(alice), b = startRun(bob), c = startRun(carol, true), d = startRun(carol);
  auto ids = [&](Who w, const std::string& q = "") {
    std::set<long long> out;
    auto r = send(port(), "GET", "/api/runs?limit=500" + q, creds_[w]);
    EXPECT_EQ(r.status, 200) << r.body;
    const json listing = r.j();  // (a range-for over r.j()["runs"] would read a destroyed temporary)
    for (const auto& run : listing["runs"]) out.insert(run["id"].get<long long>());
    return out;
  };
  const auto forAlice = ids(alice);
  EXPECT_TRUE(forAlice.count(a) && forAlice.count(c));
  EXPECT_FALSE(forAlice.count(b) || forAlice.count(d)) << "another student's runs are not listed";
  const auto forTeach = ids(teach);
  EXPECT_TRUE(forTeach.count(a) && forTeach.count(b) && forTeach.count(c));
  EXPECT_FALSE(forTeach.count(d));
  const auto forOlga = ids(olga);
  EXPECT_TRUE(forOlga.count(c));
  EXPECT_FALSE(forOlga.count(a) || forOlga.count(b) || forOlga.count(d));
  EXPECT_TRUE(ids(admin).count(d));
  EXPECT_TRUE(ids(alice, "&owner=bob").empty()) << "filtering by another user shows nothing more";
  const auto bobs = ids(teach, "&owner=bob");
  EXPECT_TRUE(bobs.count(b) && !bobs.count(a));
  // Runs name their owner.
  auto r = send(port(), "GET", "/api/runs/" + std::to_string(a), creds_[alice]).j();
  EXPECT_EQ(r["owner"], "alice");
  EXPECT_EQ(r["class"], "c1");
  EXPECT_EQ(r["you_may"]["control"], true);
  auto t = send(port(), "GET", "/api/runs/" + std::to_string(c), creds_[alice]).j();
  EXPECT_TRUE(t["you_may"]["control"].is_string()) << "the reason it is refused: " << t.dump();
  // A student cannot stop, change, share or delete another's run.
  for (auto [m, path, body] : {std::tuple{"POST", "/stop", ""}, {"PATCH", "/params", "{\"k\":3}"},
                               {"PATCH", "", "{\"shared\":true}"}, {"DELETE", "", ""}}) {
    auto x = send(port(), m, "/api/runs/" + std::to_string(b) + path, creds_[alice], body);
    EXPECT_EQ(x.status, 403) << m << " " << path << ": " << x.body;
  }
  EXPECT_EQ(send(port(), "GET", "/api/runs/" + std::to_string(b), creds_[alice]).status, 403);
}

TEST(Slots, DrivingTheArmNeedsTheSlotUnderWay) {
  // Its own labd: a calendar with nothing else on it.
  const auto db = tempDb("slots");
  makeUsers(db, {{"root", Role::admin, ""}, {"teach", Role::instructor, "c1"}, {"alice", Role::student, "c1"},
                 {"bob", Role::student, "c1"}, {"olga", Role::observer, "c1"}});
  Labd labd(db);
  auto port = [&] { return labd.port(); };
  Creds creds_[7];
  for (Who w : {admin, teach, alice, bob, olga}) creds_[w].cookie = signIn(labd.port(), kNames[w], "password-123");
  // A slot under way now, held by alice: she may start a hardware run (this labd
  // has no arm: 409 no_hardware comes after the permission), bob may not.
  const double now = rl::db::unixNow();
  auto pub = send(port(), "POST", "/api/slots", creds_[teach],
                  json{{"from", rl::db::isoFromUnix(now - 60)}, {"to", rl::db::isoFromUnix(now + 1740)}, {"length_minutes", 30}}.dump());
  ASSERT_EQ(pub.status, 201) << pub.body;
  const long long slot = pub.j()["slots"][0]["id"];
  const std::string hw = json{{"scenario", "ch5-cool-absmc-5ms"}, {"controller", "servo_direct"}, {"duration", 2}, {"backend", "hardware"}}.dump();
  auto before = send(port(), "POST", "/api/runs", creds_[alice], hw);
  EXPECT_EQ(before.status, 403) << before.body;
  EXPECT_NE(before.body.find("book a hardware slot"), std::string::npos) << before.body;
  ASSERT_EQ(send(port(), "POST", "/api/slots/" + std::to_string(slot) + "/booking", creds_[alice]).status, 200);
  EXPECT_EQ(send(port(), "POST", "/api/runs", creds_[alice], hw).error(), "no_hardware");
  auto other = send(port(), "POST", "/api/runs", creds_[bob], hw);
  EXPECT_EQ(other.status, 403);
  EXPECT_NE(other.body.find("booked by alice"), std::string::npos) << other.body;
  auto inst = send(port(), "POST", "/api/runs", creds_[teach], hw);
  EXPECT_EQ(inst.status, 403) << "not even the instructor drives in alice's slot: " << inst.body;
  EXPECT_EQ(send(port(), "POST", "/api/runs", creds_[olga], hw).status, 403);
  // Bob queues; when alice cancels, the queue gives him the slot.
  auto q = send(port(), "POST", "/api/hardware/queue", creds_[bob]);
  EXPECT_EQ(q.status, 200) << q.body;
  EXPECT_EQ(q.j()["position"], 1) << q.body;
  ASSERT_EQ(send(port(), "DELETE", "/api/slots/" + std::to_string(slot) + "/booking", creds_[alice]).status, 204);
  auto cal = send(port(), "GET", "/api/slots", creds_[bob]).j();
  bool bobHolds = false;
  for (const auto& s : cal["slots"])
    if (s["id"] == slot) bobHolds = s["holder"].is_object() && s["holder"]["name"] == "bob" && s["mine"] == true;
  EXPECT_TRUE(bobHolds) << cal.dump();
  EXPECT_EQ(send(port(), "POST", "/api/runs", creds_[bob], hw).error(), "no_hardware");
  send(port(), "DELETE", "/api/slots/" + std::to_string(slot), creds_[admin]);
}

// The per-role limits on the arm (--hardware-limits), end to end against the
// emulator: a student's duration past the limit and a gain out of its range are
// refused naming the allowed values; a torque past the role's limit is clamped
// and each clamping episode is a safety event of the run (never a silent change).
TEST(HardwareLimits, AStudentsRunIsHeldToTheRolesLimitsAndSaysSo) {
  const auto dir = freshDir("limits");
  const auto db = dir / "limits.db";
  makeUsers(db, {{"root", Role::admin, ""}, {"teach", Role::instructor, "c1"}, {"alice", Role::student, "c1"}});
  {
    std::ofstream f(dir / "limits.json");
    f << R"({"student": {"max_duration": 5, "torque_limit": 0.05, "params": {"c1": [0, 100]}}})";
  }
  Emulator emu(dir / "arm");
  Labd labd(db, {"--hardware", emu.link().string(), "--hardware-limits", (dir / "limits.json").string()});
  Creds teachC, aliceC;
  teachC.cookie = signIn(labd.port(), "teach", "password-123");
  aliceC.cookie = signIn(labd.port(), "alice", "password-123");
  const double now = rl::db::unixNow();
  auto pub = send(labd.port(), "POST", "/api/slots", teachC,
                  json{{"from", rl::db::isoFromUnix(now - 60)}, {"to", rl::db::isoFromUnix(now + 1740)}, {"length_minutes", 30}}.dump());
  ASSERT_EQ(pub.status, 201) << pub.body;
  const long long slot = pub.j()["slots"][0]["id"];
  ASSERT_EQ(send(labd.port(), "POST", "/api/slots/" + std::to_string(slot) + "/booking", aliceC).status, 200);
  json run = {{"scenario", "ch5-cool-absmc-5ms"}, {"controller", "absmc_pid"}, {"duration", 10}, {"backend", "hardware"}};
  auto tooLong = send(labd.port(), "POST", "/api/runs", aliceC, run.dump());
  EXPECT_EQ(tooLong.status, 400) << tooLong.body;
  EXPECT_NE(tooLong.body.find("at most 5 s"), std::string::npos) << tooLong.body;
  run["duration"] = 1.0;
  run["params"] = {{"c1", 500}};
  auto tooHigh = send(labd.port(), "POST", "/api/runs", aliceC, run.dump());
  EXPECT_EQ(tooHigh.status, 400) << tooHigh.body;
  EXPECT_NE(tooHigh.body.find("[0, 100]"), std::string::npos) << tooHigh.body;
  run.erase("params");
  auto started = send(labd.port(), "POST", "/api/runs", aliceC, run.dump());
  ASSERT_EQ(started.status, 201) << started.body;
  const long long id = started.j()["id"];
  json done;
  ASSERT_TRUE(eventually([&] {
    done = send(labd.port(), "GET", "/api/runs/" + std::to_string(id), aliceC).j();
    return done.value("status", "running") != "running";
  }, 60)) << done.dump();
  int byRole = 0;
  for (const auto& e : eventsOfType(done, "saturation"))
    if (e.value("detail", "").find("your role") != std::string::npos) {
      ++byRole;
      EXPECT_EQ(e.value("limit", 0.0), 0.05) << e.dump();
      EXPECT_GT(std::abs(e.value("value", 0.0)), 0.05) << e.dump();
    }
  EXPECT_GT(byRole, 0) << "the role's torque limit clamped silently: " << done.dump().substr(0, 3000);
  send(labd.port(), "DELETE", "/api/slots/" + std::to_string(slot), teachC);
}

}  // namespace
