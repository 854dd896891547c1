// Named migrations: a new database gets every one, a database from before
// named migrations (PRAGMA user_version) is carried over without losing runs,
// and a database from a newer labd is refused with its name in the message.
#include "robustlab/db/database.hpp"
#include "robustlab/db/migrations.hpp"
#include "robustlab/db/sqlite.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>

namespace {

namespace fs = std::filesystem;
using rl::db::Database;

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "rl-db-XXXXXX").string();
    path = mkdtemp(tmpl.data());
  }
  ~TempDir() { fs::remove_all(path); }
};

sqlite3* open(const fs::path& p) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(p.c_str(), &db), SQLITE_OK);
  return db;
}

TEST(Migrations, NewDatabaseHasEveryMigrationInOrder) {
  TempDir dir;
  Database db(dir.path / "new.db");
  const auto names = db.migrationNames();
  ASSERT_EQ(names.size(), rl::db::migrations().size());
  for (std::size_t i = 0; i < names.size(); ++i) EXPECT_EQ(names[i], rl::db::migrations()[i].name);
  EXPECT_EQ(db.schemaVersion(), static_cast<int>(names.size()));
}

TEST(Migrations, NamesAreUnique) {
  std::set<std::string> seen;
  for (const auto& m : rl::db::migrations()) EXPECT_TRUE(seen.insert(m.name).second) << m.name;
}

TEST(Migrations, LegacyVersionTwoDatabaseKeepsItsRuns) {
  TempDir dir;
  const auto file = dir.path / "legacy.db";
  {
    // The schema as labd wrote it before named migrations: the first two, user_version 2.
    sqlite3* raw = open(file);
    rl::db::exec(raw, rl::db::migrations()[0].sql);
    rl::db::exec(raw, rl::db::migrations()[1].sql);
    rl::db::exec(raw,
                 "INSERT INTO runs (scenario, controller, status, mode, speed, seed, duration, ts, created_at, "
                 "channels, joints, conditions, backend) VALUES ('ch2-regulation','smc','completed','fast',1,0,1,"
                 "0.001,'2026-01-01T00:00:00.000Z','[]','[]','[]','hardware')");
    rl::db::exec(raw, "PRAGMA user_version = 2");
    sqlite3_close(raw);
  }
  Database db(file);
  const auto names = db.migrationNames();
  ASSERT_GE(names.size(), 2u);
  EXPECT_EQ(names[0], "0001-runs");
  EXPECT_EQ(names[1], "0002-run-backend");
  const auto run = db.getRun(1, false);
  ASSERT_TRUE(run);
  EXPECT_EQ(run->backend, "hardware");
  EXPECT_EQ(run->status, "completed");
}

TEST(Migrations, DatabaseFromANewerLabdIsRefused) {
  TempDir dir;
  const auto file = dir.path / "newer.db";
  { Database db(file); }
  {
    sqlite3* raw = open(file);
    rl::db::exec(raw, "INSERT INTO schema_migrations (name, applied_at) VALUES ('9999-from-the-future', 'x')");
    sqlite3_close(raw);
  }
  try {
    Database db(file);
    FAIL() << "a database with an unknown migration was opened";
  } catch (const rl::db::DbError& e) {
    EXPECT_NE(std::string(e.what()).find("9999-from-the-future"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("newer labd"), std::string::npos) << e.what();
  }
}

TEST(Migrations, ReopeningAppliesNothing) {
  TempDir dir;
  { Database db(dir.path / "a.db"); }
  sqlite3* raw = open(dir.path / "a.db");
  const auto applied = rl::db::applyMigrations(raw, "a.db");
  sqlite3_close(raw);
  EXPECT_TRUE(applied.empty());
}

}  // namespace
