// Who is asking and whether they may (docs/api.md, "Accounts" and "Who may do
// what"): the access layer of labd. It identifies the asker of every request —
// the session cookie, an API token (Authorization: Bearer), or nobody — runs
// the permission table (permissions.hpp) as the route guard, and keeps what the
// table's conditions need: the arm's calendar, who watches which run.
//
// Modes:
//   single-user  no accounts exist and labd listens on loopback only: the
//                asker is the local user, who may do everything (as before
//                accounts; the dashboard says so).
//   accounts     otherwise: anonymous askers get only the public routes (health,
//                the dashboard's files, sign-in); everything else needs a user.
//
// Sessions: POST /api/login sets `rl_session` (HttpOnly, SameSite=Strict,
// Secure under TLS or --secure-cookies), an opaque random id kept server-side
// as a digest with an absolute expiry and an idle timeout (db/sessions.hpp), so
// sessions survive a restart. Failed sign-ins are limited per user name and per
// address (429 with Retry-After).
#pragma once

#include "robustlab/db/accounts.hpp"
#include "robustlab/db/audit.hpp"
#include "robustlab/db/bookings.hpp"
#include "robustlab/db/sessions.hpp"
#include "robustlab/server/api.hpp"
#include "robustlab/server/permissions.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <semaphore>
#include <string>
#include <vector>

namespace rl::server {

struct AccessOptions {
  // No accounts + loopback only → single-user mode. False when labd listens on
  // any other address: then nothing but the public routes works without a user.
  bool singleUserAllowed = true;
  db::SessionPolicy sessions;
  bool secureCookies = false;  // Secure even over plain HTTP (behind a TLS proxy)
  int userFailures = 5;        // failed sign-ins per user name per window
  int addressFailures = 20;    // failed sign-ins per peer address per window
  double failureWindow = 900;  // s
};

// Who watches which run (WebSocket clients), for the hardware strip and the
// e-stop condition. A watcher stays listed as long as its ticket lives.
class Presence {
 public:
  struct Watcher {
    long long userId = 0;
    std::string name, displayName, role;
  };
  std::shared_ptr<void> enter(long long runId, Watcher w);
  // Distinct watchers of a run, in order of arrival.
  std::vector<Watcher> watchers(long long runId) const;
  bool watching(long long runId, long long userId) const;

 private:
  struct Entry {
    long long runId;
    Watcher who;
  };
  mutable std::mutex mutex_;
  std::map<long long, Entry> entries_;  // by ticket number
  long long next_ = 1;
};

// Failed sign-ins in a sliding window, per key ("user:alice", "addr:10.0.0.7").
class LoginLimiter {
 public:
  LoginLimiter(int userLimit, int addressLimit, double window)
      : userLimit_(userLimit), addressLimit_(addressLimit), window_(window) {}
  // Seconds to wait before another try is allowed (0: now).
  double retryAfter(const std::string& user, const std::string& address, double now);
  void failed(const std::string& user, const std::string& address, double now);
  void succeeded(const std::string& user);

 private:
  double wait(const std::string& key, int limit, double now);
  std::mutex mutex_;
  std::map<std::string, std::deque<double>> failures_;
  int userLimit_, addressLimit_;
  double window_;
};

class Access final : public Authorizer {
 public:
  Access(ApiServices& svc, AccessOptions options);

  // Becomes the API's guard and svc.access.
  void install(Api& api);

  // The asker of a request. `problem` gets a reason when the request carried
  // credentials that are not valid (a revoked token, an ended session).
  Principal identify(const Request& req, std::string* problem = nullptr);
  // The route guard (Api::setGuard).
  std::optional<Response> guard(ApiServices& svc, RouteContext& ctx);
  Decision decide(const Principal& p, Action a, const ResourceOwner* resource) const override;
  // The owner of the resource a route's parameters name; nullopt when it does not exist.
  std::optional<ResourceOwner> ownerOf(Resource kind, const std::map<std::string, std::string>& params) const;

  bool singleUserMode() const;
  void usersChanged() { usersCheckedAt_ = -1e300; }
  const AccessOptions& options() const { return opt_; }

  // Set-Cookie values.
  std::string sessionCookie(const std::string& id, bool tls) const;
  std::string clearedCookie(bool tls) const;
  static constexpr const char* kCookie = "rl_session";

  // At most two password checks at once (each takes 64 MiB for ~0.1 s).
  std::counting_semaphore<2>& hashing() { return hashing_; }

  db::Accounts accounts;
  db::Sessions sessions;
  db::AuditLog audit;
  db::Bookings bookings;
  Presence presence;
  LoginLimiter limiter;

 private:
  ApiServices& svc_;
  AccessOptions opt_;
  mutable std::atomic<long long> usersCount_{0};
  mutable std::atomic<double> usersCheckedAt_{-1e300};
  std::counting_semaphore<2> hashing_{2};
};

// The value of cookie `name` in a Cookie header ("" when absent).
std::string cookieValue(const std::string& header, const std::string& name);

// {id, name, display_name, role, class}
nlohmann::json userJson(const db::User& u);
nlohmann::json principalJson(const Principal& p);

// The runs the asker may list (read_run of the table): all, or own / class / shared.
db::RunVisibility runVisibility(const RouteContext& ctx);
// {control, delete, share}: true, or the reason the table refuses it — what the
// dashboard shows for a run (absent in single-user mode: null).
nlohmann::json youMay(const RouteContext& ctx, const db::RunRecord& run);
// ApiError 403 / 401 with the table's reason unless the asker may do `action`
// on run `id` (nothing when the run does not exist: the handler answers 404).
void requireRun(ApiServices& svc, const RouteContext& ctx, Action action, long long id);

// One row of the audit log for this request: who (ctx.principal), from where
// (the peer), what. `className` "" = the asker's class.
void auditEvent(ApiServices& svc, const RouteContext& ctx, const std::string& action, const std::string& target,
                nlohmann::json detail = nlohmann::json::object(), bool ok = true, const std::string& className = "");

}  // namespace rl::server
