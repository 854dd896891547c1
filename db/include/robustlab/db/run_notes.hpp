// The author's notes of a run (migration "0007-run-notes"): free text the
// author writes before exporting the report, stored with the run and deleted
// with it. Reports print them; PATCH /api/runs/{id}/notes sets them.
#pragma once

#include "robustlab/db/database.hpp"

#include <optional>
#include <string>

namespace rl::db {

struct RunNotes {
  std::string text;
  std::string updatedAt;  // ISO 8601 UTC
  std::string updatedBy;  // who wrote them ("" in single-user mode)
};

// At most this many bytes of notes.
inline constexpr std::size_t kMaxRunNotesBytes = 20000;

// nullopt when the run has no notes.
std::optional<RunNotes> getRunNotes(Database& db, long long runId);
// Replaces the notes (empty text removes them). Throws DbError when the run does not exist.
RunNotes setRunNotes(Database& db, long long runId, const std::string& text, const std::string& by);

}  // namespace rl::db
