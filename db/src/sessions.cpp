#include "robustlab/db/sessions.hpp"

#include "robustlab/db/credentials.hpp"
#include "robustlab/db/sqlite.hpp"
#include "user_row.hpp"

#include <chrono>

namespace rl::db {

namespace {

constexpr double kTouchEvery = 60;  // s between writes of a session's last use

std::optional<User> userOf(sqlite3* db, long long id) {
  Stmt s(db, std::string("SELECT ") + detail::kUserColumns + " FROM users WHERE id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return detail::readUser(s);
}

bool plausibleSecret(const std::string& s) {
  if (s.empty() || s.size() > 128) return false;
  for (unsigned char c : s)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_'))
      return false;
  return true;
}

TokenInfo readToken(Stmt& s) {
  return {s.i64(0), s.i64(1), s.text(2), s.text(3), s.text(4), s.text(5), s.isNull(6) ? std::string() : s.text(6)};
}

constexpr const char* kTokenSelect =
    "SELECT t.id, t.user_id, u.name, t.name, t.prefix, t.created_at, t.last_used_at FROM api_tokens t "
    "JOIN users u ON u.id = t.user_id";

}  // namespace

double unixNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string Sessions::create(const User& user, const std::string& remote, const std::string& userAgent, double now) {
  const std::string id = randomToken(32);
  db_.write([&](sqlite3* db) {
    Stmt s(db,
           "INSERT INTO sessions (digest, user_id, created, last_seen, expires, remote, user_agent) "
           "VALUES (?, ?, ?, ?, ?, ?, ?)");
    s.bind(1, secretDigest(id)).bind(2, user.id).bind(3, now).bind(4, now).bind(5, now + policy_.lifetime);
    s.bind(6, remote.substr(0, 64)).bind(7, userAgent.substr(0, 200));
    s.run();
  });
  return id;
}

std::optional<SessionInfo> Sessions::resume(const std::string& id, double now) {
  if (!plausibleSecret(id)) return std::nullopt;
  const std::string digest = secretDigest(id);
  SessionInfo info;
  bool found = db_.read([&](sqlite3* db) {
    Stmt s(db, "SELECT user_id, created, last_seen, expires, remote, user_agent FROM sessions WHERE digest = ?");
    s.bind(1, digest);
    if (!s.step()) return false;
    const long long uid = s.i64(0);
    info.digest = digest;
    info.created = s.f64(1);
    info.lastSeen = s.f64(2);
    info.expires = s.f64(3);
    info.remote = s.text(4);
    info.userAgent = s.text(5);
    auto u = userOf(db, uid);
    if (!u) return false;
    info.user = *u;
    return true;
  });
  if (!found) return std::nullopt;
  if (now >= info.expires || now - info.lastSeen >= policy_.idle) {
    db_.write([&](sqlite3* db) {
      Stmt d(db, "DELETE FROM sessions WHERE digest = ?");
      d.bind(1, digest);
      d.run();
    });
    return std::nullopt;
  }
  if (now - info.lastSeen >= kTouchEvery) {
    db_.write([&](sqlite3* db) {
      Stmt u(db, "UPDATE sessions SET last_seen = ? WHERE digest = ?");
      u.bind(1, now).bind(2, digest);
      u.run();
    });
    info.lastSeen = now;
  }
  return info;
}

void Sessions::end(const std::string& id) {
  if (!plausibleSecret(id)) return;
  db_.write([&](sqlite3* db) {
    Stmt d(db, "DELETE FROM sessions WHERE digest = ?");
    d.bind(1, secretDigest(id));
    d.run();
  });
}

int Sessions::endAllOf(long long userId) {
  return db_.write([&](sqlite3* db) {
    Stmt d(db, "DELETE FROM sessions WHERE user_id = ?");
    d.bind(1, userId);
    d.run();
    return sqlite3_changes(db);
  });
}

int Sessions::sweep(double now) {
  return db_.write([&](sqlite3* db) {
    Stmt d(db, "DELETE FROM sessions WHERE expires <= ? OR last_seen <= ?");
    d.bind(1, now).bind(2, now - policy_.idle);
    d.run();
    return sqlite3_changes(db);
  });
}

Sessions::NewToken Sessions::createToken(const User& user, const std::string& name) {
  if (name.empty() || name.size() > 100) throw AccountError(AccountError::Kind::bad_input, "a token needs a name of 1 to 100 bytes");
  for (unsigned char c : name)
    if (c < 0x20 || c == 0x7f) throw AccountError(AccountError::Kind::bad_input, "a token name may not contain control characters");
  NewToken out;
  out.secret = "rlt_" + randomToken(32);
  const std::string prefix = out.secret.substr(0, 10);
  const long long id = db_.write([&](sqlite3* db) {
    Stmt s(db, "INSERT INTO api_tokens (user_id, name, digest, prefix, created_at) VALUES (?, ?, ?, ?, ?)");
    s.bind(1, user.id).bind(2, name).bind(3, secretDigest(out.secret)).bind(4, prefix).bind(5, isoNow());
    s.run();
    return sqlite3_last_insert_rowid(db);
  });
  out.info = *findToken(id);
  return out;
}

std::optional<User> Sessions::tokenUser(const std::string& secret, long long* tokenId) {
  if (secret.size() < 5 || secret.compare(0, 4, "rlt_") != 0 || !plausibleSecret(secret.substr(4))) return std::nullopt;
  const std::string digest = secretDigest(secret);
  long long tid = 0, uid = 0;
  std::string lastUsed;
  auto u = db_.read([&](sqlite3* db) -> std::optional<User> {
    Stmt s(db, "SELECT id, user_id, COALESCE(last_used_at, '') FROM api_tokens WHERE digest = ?");
    s.bind(1, digest);
    if (!s.step()) return std::nullopt;
    tid = s.i64(0);
    uid = s.i64(1);
    lastUsed = s.text(2);
    return userOf(db, uid);
  });
  if (!u) return std::nullopt;
  if (tokenId) *tokenId = tid;
  // The last use, to the minute.
  const std::string now = isoNow();
  if (lastUsed.substr(0, 16) != now.substr(0, 16)) {
    db_.write([&](sqlite3* db) {
      Stmt w(db, "UPDATE api_tokens SET last_used_at = ? WHERE id = ?");
      w.bind(1, now).bind(2, tid);
      w.run();
    });
  }
  return u;
}

std::vector<TokenInfo> Sessions::listTokens(std::optional<long long> userId) {
  return db_.read([&](sqlite3* db) {
    Stmt s(db, std::string(kTokenSelect) + " WHERE (?1 IS NULL OR t.user_id = ?1) ORDER BY t.id");
    if (userId) s.bind(1, *userId);
    else s.bindNull(1);
    std::vector<TokenInfo> out;
    while (s.step()) out.push_back(readToken(s));
    return out;
  });
}

std::optional<TokenInfo> Sessions::findToken(long long id) {
  return db_.read([&](sqlite3* db) -> std::optional<TokenInfo> {
    Stmt s(db, std::string(kTokenSelect) + " WHERE t.id = ?");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return readToken(s);
  });
}

bool Sessions::revokeToken(long long id) {
  return db_.write([&](sqlite3* db) {
    Stmt d(db, "DELETE FROM api_tokens WHERE id = ?");
    d.bind(1, id);
    d.run();
    return sqlite3_changes(db) > 0;
  });
}

}  // namespace rl::db
