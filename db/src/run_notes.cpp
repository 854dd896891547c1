#include "robustlab/db/run_notes.hpp"

#include "robustlab/db/sqlite.hpp"

namespace rl::db {

std::optional<RunNotes> getRunNotes(Database& db, long long runId) {
  return db.read([&](sqlite3* c) -> std::optional<RunNotes> {
    Stmt s(c, "SELECT notes, updated_at, updated_by FROM run_notes WHERE run_id=?");
    s.bind(1, runId);
    if (!s.step()) return std::nullopt;
    return RunNotes{s.text(0), s.text(1), s.text(2)};
  });
}

RunNotes setRunNotes(Database& db, long long runId, const std::string& text, const std::string& by) {
  RunNotes n{text, isoNow(), by};
  db.write([&](sqlite3* c) {
    Transaction tx(c);
    {
      Stmt s(c, "SELECT count(*) FROM runs WHERE id=?");
      s.bind(1, runId);
      if (!s.step() || s.i64(0) == 0) throw DbError("run " + std::to_string(runId) + " is not in the database");
    }
    if (text.empty()) {
      Stmt s(c, "DELETE FROM run_notes WHERE run_id=?");
      s.bind(1, runId);
      s.run();
    } else {
      Stmt s(c,
             "INSERT INTO run_notes (run_id, notes, updated_at, updated_by) VALUES (?,?,?,?) "
             "ON CONFLICT(run_id) DO UPDATE SET notes=excluded.notes, updated_at=excluded.updated_at, "
             "updated_by=excluded.updated_by");
      s.bind(1, runId).bind(2, text).bind(3, n.updatedAt).bind(4, by);
      s.run();
    }
    tx.commit();
  });
  return n;
}

}  // namespace rl::db
