#include "robustlab/db/audit.hpp"

#include "robustlab/db/sqlite.hpp"

namespace rl::db {

namespace {

std::string csvField(const std::string& s) {
  // Quote always; double the quotes. A leading = + - @ is prefixed with ' so
  // that a spreadsheet never runs a cell as a formula.
  std::string out = "\"";
  if (!s.empty() && (s[0] == '=' || s[0] == '+' || s[0] == '-' || s[0] == '@')) out += '\'';
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

long long AuditLog::record(AuditEntry e) {
  if (e.at.empty()) e.at = isoNow();
  return db_.write([&](sqlite3* db) {
    Stmt s(db,
           "INSERT INTO audit (at, user_id, user_name, class, remote, action, target, detail, ok) "
           "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
    s.bind(1, e.at);
    if (e.userId > 0) s.bind(2, e.userId);
    else s.bindNull(2);
    s.bind(3, e.user).bind(4, e.className).bind(5, e.remote).bind(6, e.action).bind(7, e.target);
    s.bind(8, e.detail.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)).bind(9, e.ok ? 1 : 0);
    s.run();
    return sqlite3_last_insert_rowid(db);
  });
}

std::vector<AuditEntry> AuditLog::list(const AuditFilter& f, long long* total) {
  return db_.read([&](sqlite3* db) {
    const std::string where =
        " FROM audit WHERE (?1 = '' OR user_name = ?1 COLLATE NOCASE) AND (?2 = '' OR action = ?2) "
        "AND (?3 = '' OR class = ?3 COLLATE NOCASE) AND (?4 = '' OR at >= ?4) AND (?5 = '' OR at <= ?5) AND id > ?6";
    auto bindAll = [&](Stmt& s) {
      s.bind(1, f.user).bind(2, f.action).bind(3, f.className).bind(4, f.from).bind(5, f.to).bind(6, f.afterId);
    };
    if (total) {
      Stmt c(db, "SELECT count(*)" + where);
      bindAll(c);
      *total = c.step() ? c.i64(0) : 0;
    }
    Stmt s(db, "SELECT id, at, COALESCE(user_id, 0), user_name, class, remote, action, target, detail, ok" + where +
                   " ORDER BY id DESC LIMIT ?7 OFFSET ?8");
    bindAll(s);
    s.bind(7, static_cast<long long>(f.limit)).bind(8, static_cast<long long>(f.offset));
    std::vector<AuditEntry> out;
    while (s.step()) {
      AuditEntry e;
      e.id = s.i64(0);
      e.at = s.text(1);
      e.userId = s.i64(2);
      e.user = s.text(3);
      e.className = s.text(4);
      e.remote = s.text(5);
      e.action = s.text(6);
      e.target = s.text(7);
      e.detail = nlohmann::json::parse(s.text(8), nullptr, false);
      if (e.detail.is_discarded()) e.detail = nlohmann::json::object();
      e.ok = s.i64(9) != 0;
      out.push_back(std::move(e));
    }
    return out;
  });
}

std::string AuditLog::csvHeader() { return "id,at,user,class,remote,action,target,ok,detail\r\n"; }

std::string AuditLog::csvRow(const AuditEntry& e) {
  return std::to_string(e.id) + "," + csvField(e.at) + "," + csvField(e.user) + "," + csvField(e.className) + "," +
         csvField(e.remote) + "," + csvField(e.action) + "," + csvField(e.target) + "," + (e.ok ? "1" : "0") + "," +
         csvField(e.detail.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)) + "\r\n";
}

}  // namespace rl::db
