// The audit log (db/src/audit.cpp; migration "0017-audit"): one row per
// sign-in, failed sign-in, run start/stop/delete, gain change, booking,
// emergency stop and user change — who, when, from where, what. Each row is
// committed before the request is answered (WAL: a committed row survives a
// kill -9 of labd). Rows outlive the users they name.
#pragma once

#include "robustlab/db/database.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace rl::db {

struct AuditEntry {
  long long id = 0;
  std::string at;            // ISO 8601 UTC; filled by record() when empty
  long long userId = 0;      // 0: nobody signed in (or the single-user mode, or labctl)
  std::string user;          // the user's name at the time ("" anonymous; "labctl" from the command line)
  std::string className;     // the class the action concerns (the user's, or the run's)
  std::string remote;        // the peer address ("cli" from labctl)
  std::string action;        // "login", "login_failed", "run_start", …
  std::string target;        // "run 17", "user alice", "slot 4", …
  nlohmann::json detail = nlohmann::json::object();
  bool ok = true;
};

struct AuditFilter {
  std::string user, action, className;  // "" = any
  std::string from, to;                 // ISO 8601 bounds on `at` ("" = open)
  long long afterId = 0;                // rows with a larger id only
  int limit = 200;
  int offset = 0;
};

class AuditLog {
 public:
  explicit AuditLog(Database& db) : db_(db) {}
  // Writes the row (its own transaction) and returns its id.
  long long record(AuditEntry e);
  // Newest first.
  std::vector<AuditEntry> list(const AuditFilter& f, long long* total = nullptr);
  // The header and rows as CSV (RFC 4180 quoting), oldest first.
  static std::string csvHeader();
  static std::string csvRow(const AuditEntry& e);

 private:
  Database& db_;
};

}  // namespace rl::db
