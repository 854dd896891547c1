#include "robustlab/server/access.hpp"

#include "handler_util.hpp"

#include "robustlab/hardware/backend.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <strings.h>

namespace rl::server {

using nlohmann::json;

namespace {

constexpr double kUsersCacheSeconds = 2;

std::string trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return std::string(s);
}

std::string article(db::Role r) { return r == db::Role::admin || r == db::Role::instructor || r == db::Role::observer ? "an" : "a"; }

std::string hhmm(double t) { return db::isoFromUnix(t).substr(11, 5) + " UTC"; }

}  // namespace

// ---- Presence ----

std::shared_ptr<void> Presence::enter(long long runId, Watcher w) {
  long long ticket = 0;
  {
    std::lock_guard lock(mutex_);
    ticket = next_++;
    entries_[ticket] = {runId, std::move(w)};
  }
  // The ticket's deleter takes the watcher off the list.
  return std::shared_ptr<void>(new long long(ticket), [this](void* p) {
    auto* t = static_cast<long long*>(p);
    {
      std::lock_guard lock(mutex_);
      entries_.erase(*t);
    }
    delete t;
  });
}

std::vector<Presence::Watcher> Presence::watchers(long long runId) const {
  std::lock_guard lock(mutex_);
  std::vector<Watcher> out;
  for (const auto& [ticket, e] : entries_) {
    if (e.runId != runId) continue;
    const bool seen = std::any_of(out.begin(), out.end(), [&](const Watcher& w) {
      return w.userId == e.who.userId && w.name == e.who.name;
    });
    if (!seen) out.push_back(e.who);
  }
  return out;
}

bool Presence::watching(long long runId, long long userId) const {
  std::lock_guard lock(mutex_);
  for (const auto& [ticket, e] : entries_)
    if (e.runId == runId && e.who.userId == userId) return true;
  return false;
}

// ---- LoginLimiter ----

double LoginLimiter::wait(const std::string& key, int limit, double now) {
  auto it = failures_.find(key);
  if (it == failures_.end()) return 0;
  auto& q = it->second;
  while (!q.empty() && q.front() <= now - window_) q.pop_front();
  if (q.empty()) {
    failures_.erase(it);
    return 0;
  }
  if (static_cast<int>(q.size()) < limit) return 0;
  return std::max(1.0, q.front() + window_ - now);
}

double LoginLimiter::retryAfter(const std::string& user, const std::string& address, double now) {
  std::lock_guard lock(mutex_);
  std::string u = user;
  for (auto& c : u) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return std::max(wait("user:" + u, userLimit_, now), wait("addr:" + address, addressLimit_, now));
}

void LoginLimiter::failed(const std::string& user, const std::string& address, double now) {
  std::lock_guard lock(mutex_);
  // Bounded: a flood of distinct names cannot grow the map without end.
  if (failures_.size() > 20000) {
    for (auto it = failures_.begin(); it != failures_.end();) {
      while (!it->second.empty() && it->second.front() <= now - window_) it->second.pop_front();
      it = it->second.empty() ? failures_.erase(it) : std::next(it);
    }
    if (failures_.size() > 20000) failures_.clear();
  }
  std::string u = user.substr(0, 64);
  for (auto& c : u) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const std::string& key : {"user:" + u, "addr:" + address}) {
    auto& q = failures_[key];
    q.push_back(now);
    while (q.size() > 1000) q.pop_front();
  }
}

void LoginLimiter::succeeded(const std::string& user) {
  std::lock_guard lock(mutex_);
  std::string u = user;
  for (auto& c : u) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  failures_.erase("user:" + u);
}

// ---- Access ----

Access::Access(ApiServices& svc, AccessOptions options)
    : accounts(svc.db),
      sessions(svc.db, options.sessions),
      audit(svc.db),
      bookings(svc.db),
      limiter(options.userFailures, options.addressFailures, options.failureWindow),
      svc_(svc),
      opt_(options) {}

void Access::install(Api& api) {
  api.services().access = this;
  api.setGuard([this](ApiServices& s, RouteContext& ctx) { return guard(s, ctx); });
}

bool Access::singleUserMode() const {
  if (!opt_.singleUserAllowed) return false;
  const double now = db::unixNow();
  if (now - usersCheckedAt_.load() > kUsersCacheSeconds) {
    usersCount_ = const_cast<db::Accounts&>(accounts).countUsers();
    usersCheckedAt_ = now;
  }
  return usersCount_.load() == 0;
}

std::string cookieValue(const std::string& header, const std::string& name) {
  std::string_view rest = header;
  while (!rest.empty()) {
    const auto semi = rest.find(';');
    const std::string_view part = rest.substr(0, semi);
    const auto eq = part.find('=');
    if (eq != std::string_view::npos && trim(part.substr(0, eq)) == name) return trim(part.substr(eq + 1));
    if (semi == std::string_view::npos) break;
    rest.remove_prefix(semi + 1);
  }
  return "";
}

Principal Access::identify(const Request& req, std::string* problem) {
  Principal p;
  p.remote = req.remote;
  auto asUser = [&](const db::User& u, const char* via) {
    p.kind = Principal::Kind::user;
    p.id = u.id;
    p.name = u.name;
    p.displayName = u.displayName;
    p.role = u.role;
    p.className = u.className;
    p.via = via;
  };
  const std::string& auth = req.header("authorization");
  if (!auth.empty()) {
    if (auth.size() > 7 && strncasecmp(auth.c_str(), "Bearer ", 7) == 0) {
      if (auto u = sessions.tokenUser(trim(std::string_view(auth).substr(7)))) {
        asUser(*u, "token");
        return p;
      }
      if (problem) *problem = "the API token is not valid (revoked, or mistyped); create one under your account";
    } else if (problem) {
      *problem = "the Authorization header must be 'Bearer <token>'";
    }
    p.kind = Principal::Kind::anonymous;
    return p;
  }
  const std::string id = cookieValue(req.header("cookie"), kCookie);
  if (!id.empty()) {
    if (auto s = sessions.resume(id, db::unixNow())) {
      asUser(s->user, "session");
      return p;
    }
    if (problem) *problem = "your session has ended (signed out, expired or idle too long); sign in again";
  }
  // A request relayed by a proxy comes from elsewhere: never the local user.
  const bool proxied = !req.header("x-forwarded-for").empty() || !req.header("forwarded").empty() ||
                       !req.header("x-real-ip").empty();
  p.kind = singleUserMode() && !proxied ? Principal::Kind::local : Principal::Kind::anonymous;
  return p;
}

std::optional<ResourceOwner> Access::ownerOf(Resource kind, const std::map<std::string, std::string>& params) const {
  auto idOf = [&](const char* name) -> std::optional<long long> {
    auto it = params.find(name);
    if (it == params.end()) return std::nullopt;
    long long v = 0;
    const auto [ptr, ec] = std::from_chars(it->second.data(), it->second.data() + it->second.size(), v);
    if (ec != std::errc() || ptr != it->second.data() + it->second.size() || v <= 0) return std::nullopt;
    return v;
  };
  switch (kind) {
    case Resource::none: return std::nullopt;
    case Resource::run: {
      auto id = idOf("id");
      if (!id) return std::nullopt;
      auto r = svc_.db.getRun(*id, false);
      if (!r) return std::nullopt;
      return ResourceOwner{r->ownerId, r->className, r->shared};
    }
    case Resource::user: {
      auto it = params.find("name");
      if (it == params.end()) return std::nullopt;
      auto u = const_cast<db::Accounts&>(accounts).findUser(it->second);
      if (!u) return std::nullopt;
      return ResourceOwner{u->id, u->className, false};
    }
    case Resource::token: {
      auto id = idOf("id");
      if (!id) return std::nullopt;
      auto t = const_cast<db::Sessions&>(sessions).findToken(*id);
      if (!t) return std::nullopt;
      return ResourceOwner{t->userId, "", false};
    }
    case Resource::slot: {
      auto id = idOf("id");
      if (!id) return std::nullopt;
      auto s = const_cast<db::Bookings&>(bookings).find(*id);
      if (!s) return std::nullopt;
      return ResourceOwner{s->holderId, s->holderClass.empty() ? s->className : s->holderClass, false};
    }
  }
  return std::nullopt;
}

Decision Access::decide(const Principal& p, Action a, const ResourceOwner* resource) const {
  if (p.kind == Principal::Kind::local) return {};
  const Permission perm = permissionFor(a, p.tableRole());
  const std::string verb(actionVerb(a));
  if (!perm.allowed()) {
    if (!p.signedIn()) return {false, 401, "sign in to " + verb};
    return {false, 403, std::string(db::roleName(p.role)) + "s may not " + verb};
  }
  if (resource && !(perm.relations & relationsOf(p, *resource))) {
    std::vector<std::string> ok;
    if (perm.relations & rel_own) ok.emplace_back("their own");
    if (perm.relations & rel_class) ok.emplace_back("their class's");
    if (perm.relations & rel_shared) ok.emplace_back("shared");
    std::string list;
    for (std::size_t i = 0; i < ok.size(); ++i) list += (i ? (i + 1 == ok.size() ? " or " : ", ") : "") + ok[i];
    return {false, 403,
            article(p.role) + " " + std::string(db::roleName(p.role)) + " may " + verb + " only when it is " + list};
  }
  const double now = db::unixNow();
  switch (perm.condition) {
    case Condition::none: break;
    case Condition::holds_slot:
    case Condition::slot_free_or_held: {
      auto slot = const_cast<db::Bookings&>(bookings).at(now);
      const bool holds = slot && slot->holderId == p.id;
      if (perm.condition == Condition::holds_slot && !holds) {
        if (slot && slot->holderId)
          return {false, 403, "the arm is booked by " + slot->holderDisplay + " until " + hhmm(slot->ends) +
                                  "; book a slot of your own to drive it"};
        return {false, 403, "book a hardware slot to drive the arm: you hold none now"};
      }
      if (perm.condition == Condition::slot_free_or_held && slot && slot->holderId && !holds)
        return {false, 403, "the arm is booked by " + slot->holderDisplay + " until " + hhmm(slot->ends)};
      break;
    }
    case Condition::watching_hardware: {
      const std::string owner = svc_.hw ? svc_.hw->owner() : std::string();
      long long run = 0;
      std::from_chars(owner.data(), owner.data() + owner.size(), run);
      if (run <= 0) return {false, 403, "no run is driving the arm"};
      if (presence.watching(run, p.id)) break;
      if (auto r = svc_.db.getRun(run, false); r && r->ownerId == p.id) break;
      return {false, 403, "you can stop the arm while you watch the run that drives it (run " + owner + ")"};
    }
  }
  return {};
}

std::optional<Response> Access::guard(ApiServices&, RouteContext& ctx) {
  // Public routes answered on the I/O thread (the health check) must never wait
  // for the database: nobody is identified there.
  if (ctx.route->exec == Exec::io && ctx.route->action == Action::public_) {
    ctx.principal.kind = Principal::Kind::anonymous;
    ctx.principal.remote = ctx.req.remote;
    return std::nullopt;
  }
  std::string problem;
  ctx.principal = identify(ctx.req, &problem);
  if (ctx.principal.kind == Principal::Kind::local) return std::nullopt;
  ctx.authz = this;
  ctx.may = [this, &ctx](Action a) { return decide(ctx.principal, a, nullptr).allowed; };
  const Action action = ctx.route->action;
  if (action == Action::public_) return std::nullopt;
  if (!problem.empty() && !ctx.principal.signedIn()) return errorResponse(401, "unauthorized", problem);
  const auto owner = ownerOf(ctx.route->resource, ctx.params);
  const Decision d = decide(ctx.principal, action, owner ? &*owner : nullptr);
  if (!d.allowed) return errorResponse(d.status, d.status == 401 ? "unauthorized" : "forbidden", d.reason);
  return std::nullopt;
}

std::string Access::sessionCookie(const std::string& id, bool tls) const {
  std::string c = std::string(kCookie) + "=" + id + "; Path=/; HttpOnly; SameSite=Strict; Max-Age=" +
                  std::to_string(static_cast<long long>(opt_.sessions.lifetime));
  if (tls || opt_.secureCookies) c += "; Secure";
  return c;
}

std::string Access::clearedCookie(bool tls) const {
  std::string c = std::string(kCookie) + "=; Path=/; HttpOnly; SameSite=Strict; Max-Age=0";
  if (tls || opt_.secureCookies) c += "; Secure";
  return c;
}

json userJson(const db::User& u) {
  return {{"id", u.id},
          {"name", u.name},
          {"display_name", u.displayName},
          {"role", db::roleName(u.role)},
          {"class", u.className.empty() ? json() : json(u.className)}};
}

json principalJson(const Principal& p) {
  if (!p.signedIn()) return nullptr;
  return {{"id", p.id},
          {"name", p.name},
          {"display_name", p.displayName},
          {"role", db::roleName(p.role)},
          {"class", p.className.empty() ? json() : json(p.className)}};
}

db::RunVisibility runVisibility(const RouteContext& ctx) {
  db::RunVisibility v;
  if (!ctx.authz || ctx.principal.kind == Principal::Kind::local) return v;
  const Permission p = permissionFor(Action::read_run, ctx.principal.tableRole());
  if (p.relations & rel_other) return v;
  v.all = false;
  if ((p.relations & rel_own) && ctx.principal.signedIn()) v.ownerId = ctx.principal.id;
  if (p.relations & rel_class) v.className = ctx.principal.className;
  v.shared = (p.relations & rel_shared) != 0;
  return v;
}

json youMay(const RouteContext& ctx, const db::RunRecord& r) {
  if (!ctx.authz) return nullptr;
  const ResourceOwner owner{r.ownerId, r.className, r.shared};
  json may = json::object();
  for (auto [key, action] : {std::pair{"control", Action::control_run}, std::pair{"delete", Action::delete_run},
                             std::pair{"share", Action::share_run}}) {
    const Decision d = ctx.decide(action, &owner);
    may[key] = d.allowed ? json(true) : json(d.reason);
  }
  return may;
}

void requireRun(ApiServices& svc, const RouteContext& ctx, Action action, long long id) {
  if (!ctx.authz) return;
  auto r = svc.db.getRun(id, false);
  if (!r) return;
  ctx.requireOn(action, ResourceOwner{r->ownerId, r->className, r->shared});
}

void auditEvent(ApiServices& svc, const RouteContext& ctx, const std::string& action, const std::string& target,
                json detail, bool ok, const std::string& className) {
  db::AuditEntry e;
  e.userId = ctx.principal.id;
  e.user = ctx.principal.kind == Principal::Kind::user ? ctx.principal.name
                                                       : (ctx.principal.kind == Principal::Kind::local ? "local" : "");
  e.className = className.empty() ? ctx.principal.className : className;
  e.remote = ctx.req.remote;
  e.action = action;
  e.target = target;
  e.detail = std::move(detail);
  e.ok = ok;
  db::AuditLog(svc.db).record(std::move(e));
}

}  // namespace rl::server
