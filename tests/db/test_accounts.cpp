// Accounts in the lab database: users with Argon2id hashes, classes, sessions
// with expiry and idle timeout that survive reopening the database, API tokens
// stored as digests, the audit log, and the arm's calendar.
#include "robustlab/db/accounts.hpp"
#include "robustlab/db/audit.hpp"
#include "robustlab/db/bookings.hpp"
#include "robustlab/db/credentials.hpp"
#include "robustlab/db/sessions.hpp"
#include "robustlab/db/sqlite.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

namespace {

namespace fs = std::filesystem;
using namespace rl::db;

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "rl-acc-XXXXXX").string();
    path = mkdtemp(tmpl.data());
  }
  ~TempDir() { fs::remove_all(path); }
};

TEST(Credentials, Argon2idHashesVerifyAndAreSalted) {
  const std::string h1 = hashPassword("correct horse");
  const std::string h2 = hashPassword("correct horse");
  EXPECT_EQ(h1.rfind("$argon2id$", 0), 0u) << h1;
  EXPECT_NE(h1, h2);
  EXPECT_TRUE(verifyPassword(h1, "correct horse"));
  EXPECT_FALSE(verifyPassword(h1, "correct horsf"));
  EXPECT_FALSE(verifyPassword("", "x"));
  EXPECT_FALSE(verifyPassword("garbage", "x"));
  EXPECT_EQ(generatePassword().size(), 16u);
  EXPECT_NE(generatePassword(), generatePassword());
  EXPECT_EQ(randomToken(32).size(), 43u);
  EXPECT_EQ(secretDigest("abc").size(), 64u);
  EXPECT_EQ(secretDigest("abc"), secretDigest("abc"));
  EXPECT_FALSE(passwordProblem("short").empty());
  EXPECT_FALSE(passwordProblem("with\nnewline").empty());
  EXPECT_TRUE(passwordProblem("long enough").empty());
}

TEST(AccountsStore, UsersRolesClassesAndPasswords) {
  TempDir dir;
  Database db(dir.path / "a.db");
  Accounts acc(db);
  EXPECT_EQ(acc.countUsers(), 0);
  const User admin = acc.addUser({"root", "The Admin", Role::admin, ""}, "password-1");
  const User alice = acc.addUser({"alice", "", Role::student, "CTRL101"}, "password-2");
  acc.addUser({"bob", "Bob B", Role::student, "ctrl101"}, "password-3");
  EXPECT_EQ(alice.displayName, "alice");
  EXPECT_EQ(alice.className, "CTRL101");
  EXPECT_EQ(acc.findUser("BOB")->className, "CTRL101") << "class names are case-insensitive, first spelling kept";
  EXPECT_EQ(acc.countUsers(), 3);
  EXPECT_EQ(acc.countAdmins(), 1);
  EXPECT_EQ(acc.listUsers("ctrl101").size(), 2u);
  ASSERT_EQ(acc.listClasses().size(), 1u);
  EXPECT_EQ(acc.listClasses()[0].members, 2);

  // Bad input names what is wrong.
  EXPECT_THROW(acc.addUser({"Alice", "", Role::student, ""}, "password-x"), AccountError);
  EXPECT_THROW(acc.addUser({"bad name", "", Role::student, ""}, "password-x"), AccountError);
  EXPECT_THROW(acc.addUser({"-x", "", Role::student, ""}, "password-x"), AccountError);
  EXPECT_THROW(acc.addUser({"carol", "", Role::student, ""}, "short"), AccountError);
  try {
    acc.addUser({"alice", "", Role::student, ""}, "password-x");
    FAIL();
  } catch (const AccountError& e) {
    EXPECT_EQ(e.kind(), AccountError::Kind::conflict);
    EXPECT_NE(std::string(e.what()).find("alice"), std::string::npos);
  }

  // The stored hash is Argon2id, never the password.
  const std::string stored = db.read([](sqlite3* c) {
    Stmt s(c, "SELECT password_hash FROM users WHERE name = 'alice'");
    s.step();
    return s.text(0);
  });
  EXPECT_EQ(stored.rfind("$argon2id$", 0), 0u);
  EXPECT_EQ(stored.find("password-2"), std::string::npos);

  EXPECT_TRUE(acc.checkPassword("alice", "password-2"));
  EXPECT_TRUE(acc.checkPassword("ALICE", "password-2"));
  EXPECT_FALSE(acc.checkPassword("alice", "password-3"));
  EXPECT_FALSE(acc.checkPassword("nobody", "password-2"));
  acc.setPassword("alice", "new-password");
  EXPECT_FALSE(acc.checkPassword("alice", "password-2"));
  EXPECT_TRUE(acc.checkPassword("alice", "new-password"));

  const User up = acc.updateUser("alice", Role::instructor, std::string("Alice A"), std::string("ctrl202"));
  EXPECT_EQ(up.role, Role::instructor);
  EXPECT_EQ(up.displayName, "Alice A");
  EXPECT_EQ(up.className, "ctrl202");

  // The last admin stays.
  EXPECT_THROW(acc.removeUser("root"), AccountError);
  EXPECT_THROW(acc.updateUser("root", Role::student, {}, {}), AccountError);
  EXPECT_TRUE(acc.removeUser("bob"));
  EXPECT_FALSE(acc.removeUser("bob"));
  EXPECT_EQ(acc.userById(admin.id)->name, "root");
}

TEST(SessionsStore, ExpiryIdleTimeoutAndRestart) {
  TempDir dir;
  const fs::path file = dir.path / "s.db";
  std::string id;
  long long uid = 0;
  const double t0 = 1'800'000'000;
  {
    Database db(file);
    Accounts acc(db);
    const User u = acc.addUser({"alice", "", Role::student, "c1"}, "password-2");
    uid = u.id;
    Sessions s(db, {3600, 600});
    id = s.create(u, "10.0.0.7", "test", t0);
    EXPECT_EQ(id.size(), 43u);
    auto got = s.resume(id, t0 + 10);
    ASSERT_TRUE(got);
    EXPECT_EQ(got->user.name, "alice");
    EXPECT_FALSE(s.resume(id + "x", t0 + 10));
    EXPECT_FALSE(s.resume("", t0));
    EXPECT_FALSE(s.resume(std::string(5000, 'a'), t0));
    EXPECT_FALSE(s.resume("a'; DROP TABLE users; --", t0));
    // Only the digest is stored.
    const long long plain = db.read([&](sqlite3* c) {
      Stmt st(c, "SELECT count(*) FROM sessions WHERE digest = ?");
      st.bind(1, id);
      st.step();
      return st.i64(0);
    });
    EXPECT_EQ(plain, 0);
  }
  {
    // Reopened (a labd restart): still valid; used within the idle timeout keeps it alive.
    Database db(file);
    Sessions s(db, {3600, 600});
    ASSERT_TRUE(s.resume(id, t0 + 500));
    ASSERT_TRUE(s.resume(id, t0 + 1000)) << "last use refreshed at t0+500";
    EXPECT_FALSE(s.resume(id, t0 + 1000 + 601)) << "idle timeout";
    EXPECT_FALSE(s.resume(id, t0 + 1001)) << "an expired session is deleted";
    Accounts acc(db);
    const User u = *acc.userById(uid);
    const std::string id2 = s.create(u, "", "", t0);
    for (double t = t0 + 300; t < t0 + 3600; t += 300) ASSERT_TRUE(s.resume(id2, t)) << t - t0;
    EXPECT_FALSE(s.resume(id2, t0 + 3600)) << "absolute lifetime";
    const std::string id3 = s.create(u, "", "", t0);
    acc.setPassword("alice", "another-password");
    EXPECT_FALSE(s.resume(id3, t0 + 1)) << "a new password ends the sessions";
    const std::string id4 = s.create(u, "", "", t0);
    EXPECT_TRUE(acc.removeUser("alice"));
    EXPECT_FALSE(s.resume(id4, t0 + 1)) << "a removed user's sessions end";
  }
}

TEST(SessionsStore, TokensAreListedRevocableAndStoredAsDigests) {
  TempDir dir;
  Database db(dir.path / "t.db");
  Accounts acc(db);
  const User u = acc.addUser({"alice", "", Role::student, ""}, "password-2");
  const User v = acc.addUser({"bob", "", Role::student, ""}, "password-3");
  Sessions s(db);
  auto t1 = s.createToken(u, "laptop script");
  auto t2 = s.createToken(v, "ci");
  EXPECT_EQ(t1.secret.rfind("rlt_", 0), 0u);
  EXPECT_EQ(t1.info.prefix, t1.secret.substr(0, 10));
  long long tid = 0;
  auto who = s.tokenUser(t1.secret, &tid);
  ASSERT_TRUE(who);
  EXPECT_EQ(who->name, "alice");
  EXPECT_EQ(tid, t1.info.id);
  EXPECT_FALSE(s.tokenUser("rlt_nope"));
  EXPECT_FALSE(s.tokenUser(t1.secret.substr(4)));
  EXPECT_EQ(s.listTokens(u.id).size(), 1u);
  EXPECT_EQ(s.listTokens(std::nullopt).size(), 2u);
  EXPECT_FALSE(s.listTokens(u.id)[0].lastUsedAt.empty());
  EXPECT_TRUE(s.revokeToken(t1.info.id));
  EXPECT_FALSE(s.tokenUser(t1.secret));
  EXPECT_TRUE(s.tokenUser(t2.secret));
  EXPECT_THROW(s.createToken(u, ""), AccountError);
}

TEST(AuditStore, RowsFiltersAndCsv) {
  TempDir dir;
  Database db(dir.path / "l.db");
  AuditLog log(db);
  log.record({0, "", 3, "alice", "c1", "10.0.0.7", "login", "user alice", {}, true});
  log.record({0, "", 0, "mallory", "", "10.0.0.9", "login_failed", "user mallory", {{"reason", "bad password"}}, false});
  log.record({0, "", 3, "alice", "c1", "10.0.0.7", "run_start", "run 4", {{"scenario", "=cmd()"}}, true});
  long long total = 0;
  auto all = log.list({}, &total);
  ASSERT_EQ(total, 3);
  EXPECT_EQ(all[0].action, "run_start") << "newest first";
  EXPECT_EQ(all[1].detail["reason"], "bad password");
  EXPECT_FALSE(all[1].ok);
  AuditFilter f;
  f.user = "ALICE";
  EXPECT_EQ(log.list(f).size(), 2u);
  f = {};
  f.action = "login_failed";
  EXPECT_EQ(log.list(f).size(), 1u);
  f = {};
  f.className = "c1";
  EXPECT_EQ(log.list(f).size(), 2u);
  const std::string row = AuditLog::csvRow(all[0]);
  EXPECT_NE(row.find("\"{\"\"scenario\"\":\"\"=cmd()\"\"}\""), std::string::npos) << row;
  AuditEntry formula;
  formula.user = "=HYPERLINK(1)";
  EXPECT_NE(AuditLog::csvRow(formula).find("\"'=HYPERLINK(1)\""), std::string::npos);
}

TEST(BookingsStore, PublishBookQueueAndTimes) {
  TempDir dir;
  Database db(dir.path / "b.db");
  Accounts acc(db);
  const User teacher = acc.addUser({"teach", "", Role::instructor, "c1"}, "password-1");
  const User alice = acc.addUser({"alice", "", Role::student, "c1"}, "password-2");
  const User bob = acc.addUser({"bob", "", Role::student, "c1"}, "password-3");
  Bookings b(db);
  const double now = 1'800'000'000;
  auto slots = b.publish(now, now + 3 * 1800 + 100, 1800, "c1", teacher, now);
  ASSERT_EQ(slots.size(), 3u) << "a last partial slot is dropped";
  EXPECT_EQ(slots[1].starts, now + 1800);
  EXPECT_THROW(b.publish(now + 1000, now + 5000, 1800, "", teacher, now), AccountError) << "overlap";
  EXPECT_THROW(b.publish(now - 7200, now - 3600, 1800, "", teacher, now), AccountError) << "past";
  EXPECT_THROW(b.publish(now, now + 7200, 10, "", teacher, now), AccountError) << "too short";
  EXPECT_EQ(b.at(now + 1800 + 5)->id, slots[1].id);
  EXPECT_FALSE(b.at(now + 3 * 1800 + 5));

  b.book(slots[0].id, alice, now);
  EXPECT_THROW(b.book(slots[0].id, bob, now), AccountError);
  EXPECT_EQ(b.find(slots[0].id)->holder, "alice");
  EXPECT_EQ(b.heldBy(alice.id, now).size(), 1u);
  b.book(slots[1].id, alice, now);
  b.book(slots[2].id, alice, now);
  // Bob waits for the next free slot; it comes when alice cancels one.
  EXPECT_EQ(b.joinQueue(bob, now), 1);
  EXPECT_EQ(b.joinQueue(bob, now + 5), 1);
  auto allowed = [](const QueueEntry&, const Slot&) { return true; };
  EXPECT_TRUE(b.assignFromQueue(now, allowed).empty());
  EXPECT_TRUE(b.release(slots[2].id));
  auto given = b.assignFromQueue(now, allowed);
  ASSERT_EQ(given.size(), 1u);
  EXPECT_EQ(given[0].holder, "bob");
  EXPECT_TRUE(b.queue().empty());
  EXPECT_THROW(b.book(slots[0].id, bob, now + 1800), AccountError) << "ended";
  EXPECT_TRUE(b.remove(slots[2].id));

  EXPECT_EQ(isoFromUnix(now), "2027-01-15T08:00:00Z");
  EXPECT_EQ(unixFromIso("2027-01-15T08:00:00Z"), now);
  EXPECT_EQ(unixFromIso("2027-01-15T08:00Z"), now);
  EXPECT_EQ(unixFromIso("2027-01-15T09:00:00.500+01:00"), now + 0.5);
  EXPECT_FALSE(unixFromIso("2027-02-30T08:00:00Z"));
  EXPECT_FALSE(unixFromIso("2027-01-15 08:00:00"));
  EXPECT_FALSE(unixFromIso("2027-01-15T08:00:00"));
  EXPECT_FALSE(unixFromIso(""));
}

TEST(RunOwner, StoredListedAndFilteredByVisibility) {
  TempDir dir;
  Database db(dir.path / "r.db");
  auto make = [&](long long owner, const std::string& name, const std::string& cls, bool shared) {
    RunRecord r;
    r.scenario = "ch2-regulation";
    r.controller = "smc";
    r.createdAt = isoNow();
    r.ownerId = owner;
    r.owner = name;
    r.className = cls;
    r.shared = shared;
    return db.createRun(r);
  };
  const long long a = make(1, "alice", "c1", false);
  make(2, "bob", "c1", false);
  const long long c = make(3, "carol", "c2", true);
  make(0, "", "", false);
  const auto got = db.getRun(a, false);
  EXPECT_EQ(got->owner, "alice");
  EXPECT_EQ(got->ownerId, 1);
  EXPECT_EQ(got->className, "c1");
  EXPECT_FALSE(got->shared);
  long long total = 0;
  RunFilter f;
  EXPECT_EQ(db.listRuns(f, &total).size(), 4u);
  f.visible = {false, 1, "", true};
  auto mine = db.listRuns(f, &total);
  ASSERT_EQ(total, 2) << "own + shared";
  EXPECT_EQ(mine[0].id, c);
  f.visible = {false, 0, "C1", false};
  EXPECT_EQ(db.listRuns(f, &total).size(), 2u);
  f.visible = {false, 0, "", false};
  EXPECT_EQ(db.listRuns(f, &total).size(), 0u);
  f = {};
  f.owner = "BOB";
  EXPECT_EQ(db.listRuns(f, &total).size(), 1u);
  EXPECT_TRUE(db.setShared(a, true));
  EXPECT_TRUE(db.getRun(a, false)->shared);
  EXPECT_FALSE(db.setShared(999, true));
}

}  // namespace
