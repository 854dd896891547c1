// The author's notes of a run: stored, replaced, removed, deleted with the run.
#include "robustlab/db/database.hpp"
#include "robustlab/db/run_notes.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

namespace {

namespace fs = std::filesystem;
using namespace rl::db;

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "rl-notes-XXXXXX").string();
    path = mkdtemp(tmpl.data());
  }
  ~TempDir() { fs::remove_all(path); }
};

long long addRun(Database& db) {
  RunRecord r;
  r.scenario = "ch2-regulation";
  r.controller = "ibsmc";
  r.createdAt = isoNow();
  return db.createRun(r);
}

TEST(RunNotes, SetReplaceAndRemove) {
  TempDir dir;
  Database db(dir.path / "runs.db");
  const long long id = addRun(db);
  EXPECT_FALSE(getRunNotes(db, id));
  setRunNotes(db, id, "Gains of (2.33); k raised at t = 2 s.\nσ1 = 10", "ana");
  auto n = getRunNotes(db, id);
  ASSERT_TRUE(n);
  EXPECT_EQ(n->text, "Gains of (2.33); k raised at t = 2 s.\nσ1 = 10");
  EXPECT_EQ(n->updatedBy, "ana");
  EXPECT_FALSE(n->updatedAt.empty());
  setRunNotes(db, id, "second version", "");
  EXPECT_EQ(getRunNotes(db, id)->text, "second version");
  setRunNotes(db, id, "", "");
  EXPECT_FALSE(getRunNotes(db, id));
}

TEST(RunNotes, GoWithTheRunAndNeedOne) {
  TempDir dir;
  Database db(dir.path / "runs.db");
  const long long id = addRun(db);
  setRunNotes(db, id, "notes", "");
  ASSERT_TRUE(db.deleteRun(id));
  EXPECT_FALSE(getRunNotes(db, id));
  EXPECT_THROW(setRunNotes(db, id, "for a deleted run", ""), DbError);
  EXPECT_THROW(setRunNotes(db, 424242, "no such run", ""), DbError);
}

}  // namespace
