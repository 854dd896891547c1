// The database schema as an ordered list of NAMED migrations (db/src/migrations.cpp).
//
// Each migration is applied once, in list order, in its own transaction, and
// recorded in the table schema_migrations(name, applied_at). Names, not
// numbers, so that work on several features can add migrations side by side.
// Append only: never edit, rename or reorder a migration that has shipped.
// A database holding a migration this build does not know was written by a
// newer labd and is refused.
#pragma once

#include <sqlite3.h>

#include <span>
#include <string>
#include <vector>

namespace rl::db {

struct Migration {
  const char* name;                   // "0003-users"
  const char* sql;                    // may be empty when `code` does the work
  void (*code)(sqlite3*) = nullptr;   // optional C++ step after the SQL (e.g. converting old rows)
};

std::span<const Migration> migrations();

// Brings the database up to date; returns the names it applied. Throws DbError
// (with `where`, the file name, in the message) on a newer database or a failure.
std::vector<std::string> applyMigrations(sqlite3* db, const std::string& where);

// The names applied so far, in order.
std::vector<std::string> appliedMigrations(sqlite3* db);

}  // namespace rl::db
