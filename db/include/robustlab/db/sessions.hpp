// Sign-in sessions and personal API tokens (db/src/sessions.cpp; migration
// "0016-accounts"). Both are random secrets (credentials.hpp) handed to the
// client once; the database keeps only their BLAKE2b digests, so sessions
// survive a labd restart and a copy of the database opens none of them.
//
// A session has an absolute expiry (from its creation) and an idle timeout
// (from its last use); lookups past either delete it. Times are Unix seconds.
#pragma once

#include "robustlab/db/accounts.hpp"

#include <optional>
#include <string>
#include <vector>

namespace rl::db {

struct SessionPolicy {
  double lifetime = 12 * 3600.0;  // s from sign-in
  double idle = 2 * 3600.0;       // s since the last request
};

struct SessionInfo {
  std::string digest;  // stored key (never the id itself)
  User user;
  double created = 0, lastSeen = 0, expires = 0;
  std::string remote, userAgent;
};

struct TokenInfo {
  long long id = 0;
  long long userId = 0;
  std::string userName, name, prefix, createdAt, lastUsedAt;
};

class Sessions {
 public:
  Sessions(Database& db, SessionPolicy policy = {}) : db_(db), policy_(policy) {}

  // A new session for `user`; returns the secret id for the cookie.
  std::string create(const User& user, const std::string& remote, const std::string& userAgent, double now);
  // The session of `id` when it is valid at `now`; refreshes its last use
  // (written at most once a minute). Expired sessions are deleted.
  std::optional<SessionInfo> resume(const std::string& id, double now);
  void end(const std::string& id);
  int endAllOf(long long userId);
  // Deletes expired sessions; returns how many.
  int sweep(double now);
  const SessionPolicy& policy() const { return policy_; }

  // API tokens: "rlt_" + 43 characters. The secret is returned once.
  struct NewToken {
    TokenInfo info;
    std::string secret;
  };
  NewToken createToken(const User& user, const std::string& name);
  std::optional<User> tokenUser(const std::string& secret, long long* tokenId = nullptr);
  std::vector<TokenInfo> listTokens(std::optional<long long> userId);
  std::optional<TokenInfo> findToken(long long id);
  bool revokeToken(long long id);

 private:
  Database& db_;
  SessionPolicy policy_;
};

// Unix time now, in seconds.
double unixNow();

}  // namespace rl::db
