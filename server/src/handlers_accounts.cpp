// Accounts: POST /api/login, /api/logout; GET /api/me; POST /api/me/password;
// /api/tokens; /api/users; /api/classes (docs/api.md, "Accounts").
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/db/credentials.hpp"
#include "robustlab/server/access.hpp"

#include <chrono>
#include <cmath>
#include <strings.h>

namespace rl::server {

using nlohmann::json;

namespace {

Access& access(ApiServices& svc) {
  if (!svc.access) throw ApiError(404, "not_found", "this labd has no accounts");
  return *svc.access;
}

std::string stringField(const json& body, const std::string& key, bool required = true) {
  if (!body.contains(key)) {
    if (required) throw ApiError(400, "bad_request", "'" + key + "' is missing");
    return "";
  }
  if (!body[key].is_string()) throw ApiError(400, "wrong_type", "'" + key + "' must be a string");
  return body[key].get<std::string>();
}

[[noreturn]] void accountError(const db::AccountError& e) {
  switch (e.kind()) {
    case db::AccountError::Kind::not_found: throw ApiError(404, "not_found", e.what());
    case db::AccountError::Kind::conflict: throw ApiError(409, "conflict", e.what());
    case db::AccountError::Kind::bad_input: break;
  }
  throw ApiError(400, "bad_request", e.what());
}

db::Role roleField(const json& body) {
  const std::string r = stringField(body, "role");
  auto role = db::parseRole(r);
  if (!role) throw ApiError(400, "bad_request", "unknown role '" + r + "'; allowed: " + join(db::roleNames()), db::roleNames());
  return *role;
}

// An instructor manages students and observers of their own class only.
void checkInstructorScope(const RouteContext& ctx, std::optional<db::Role> role, const std::optional<std::string>& cls) {
  if (!ctx.principal.signedIn() || ctx.principal.role != db::Role::instructor) return;
  if (role && *role != db::Role::student && *role != db::Role::observer)
    throw ApiError(403, "forbidden", "an instructor may give only the roles student and observer");
  if (cls && strcasecmp(cls->c_str(), ctx.principal.className.c_str()) != 0)
    throw ApiError(403, "forbidden", "an instructor may manage only their class ('" + ctx.principal.className + "')");
}

json permissionsJson(const RouteContext& ctx) {
  json out = json::object();
  for (Action a : allActions()) {
    if (a == Action::public_) continue;
    const Decision d = ctx.decide(a);
    json j = {{"allowed", d.allowed}};
    if (!d.allowed) j["reason"] = d.reason;
    if (ctx.principal.kind == Principal::Kind::user) {
      const Permission p = permissionFor(a, ctx.principal.tableRole());
      json scope = json::array();
      if (p.relations == rel_any) scope.push_back("all");
      else {
        if (p.relations & rel_own) scope.push_back("own");
        if (p.relations & rel_class) scope.push_back("class");
        if (p.relations & rel_shared) scope.push_back("shared");
      }
      j["scope"] = scope;
    }
    out[std::string(actionName(a))] = j;
  }
  return out;
}

Response noContent() {
  Response r;
  r.status = 204;
  r.contentType.clear();
  return r;
}

json tokenJson(const db::TokenInfo& t) {
  return {{"id", t.id},
          {"user", t.userName},
          {"name", t.name},
          {"prefix", t.prefix},
          {"created_at", t.createdAt},
          {"last_used_at", t.lastUsedAt.empty() ? json() : json(t.lastUsedAt)}};
}

// A refused sign-in: the row names the account that was tried (unverified, so
// without a user id) and where from, so that ?user=NAME finds attacks on NAME.
void auditRefusedSignIn(ApiServices& svc, const RouteContext& ctx, const std::string& action, const std::string& name,
                        json detail) {
  db::AuditEntry e;
  e.user = name;
  e.remote = ctx.req.remote;
  e.action = action;
  e.target = "user " + name;
  e.detail = std::move(detail);
  e.ok = false;
  db::AuditLog(svc.db).record(std::move(e));
}

}  // namespace

Response postLogin(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"user", "password"});
  const std::string name = stringField(body, "user");
  const std::string password = stringField(body, "password");
  if (name.empty() || name.size() > 64) throw ApiError(400, "bad_request", "'user' must be a user name of 1 to 64 characters");
  if (password.size() > 1024) throw ApiError(400, "bad_request", "'password' may have at most 1024 bytes");
  const double now = db::unixNow();
  const std::string remote = ctx.req.remote;
  if (const double wait = acc.limiter.retryAfter(name, remote, now); wait > 0) {
    auditRefusedSignIn(svc, ctx, "login_refused", name, {{"reason", "too many failed sign-ins"}});
    Response r = errorResponse(429, "too_many_requests",
                               "too many failed sign-ins for '" + name + "' or from " + remote + "; try again in " +
                                   std::to_string(static_cast<long long>(std::ceil(wait))) + " s");
    r.headers.emplace_back("Retry-After", std::to_string(static_cast<long long>(std::ceil(wait))));
    return r;
  }
  if (!acc.hashing().try_acquire_for(std::chrono::seconds(10)))
    throw ApiError(503, "busy", "too many sign-ins at once; try again in a few seconds");
  std::optional<db::User> user;
  try {
    user = acc.accounts.checkPassword(name, password);
  } catch (...) {
    acc.hashing().release();
    throw;
  }
  acc.hashing().release();
  if (!user) {
    acc.limiter.failed(name, remote, now);
    auditRefusedSignIn(svc, ctx, "login_failed", name, {{"reason", "wrong user name or password"}});
    throw ApiError(401, "bad_credentials", "wrong user name or password");
  }
  acc.limiter.succeeded(name);
  const std::string id = acc.sessions.create(*user, remote, ctx.req.header("user-agent"), now);
  ctx.principal.kind = Principal::Kind::user;
  ctx.principal.id = user->id;
  ctx.principal.name = user->name;
  ctx.principal.className = user->className;
  auditEvent(svc, ctx, "login", "user " + user->name, {{"via", "password"}});
  Response r = jsonResponse(200, {{"user", userJson(*user)},
                                  {"expires_at", db::isoFromUnix(now + acc.sessions.policy().lifetime)},
                                  {"idle_timeout_s", acc.sessions.policy().idle}});
  r.headers.emplace_back("Set-Cookie", acc.sessionCookie(id, ctx.req.tls));
  r.headers.emplace_back("Cache-Control", "no-store");
  return r;
}

Response postLogout(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const std::string id = cookieValue(ctx.req.header("cookie"), Access::kCookie);
  if (!id.empty()) acc.sessions.end(id);
  if (ctx.principal.signedIn()) auditEvent(svc, ctx, "logout", "user " + ctx.principal.name);
  Response r = noContent();
  r.headers.emplace_back("Set-Cookie", acc.clearedCookie(ctx.req.tls));
  return r;
}

Response getMe(ApiServices& svc, RouteContext& ctx) {
  const bool single = ctx.principal.kind == Principal::Kind::local;
  json out = {{"mode", single ? "single-user" : "accounts"},
              {"user", principalJson(ctx.principal)},
              {"via", ctx.principal.via.empty() ? json() : json(ctx.principal.via)},
              {"tls", ctx.req.tls},
              {"permissions", permissionsJson(ctx)}};
  if (single)
    out["notice"] = "single-user mode: there are no accounts and labd listens on this computer only, so whoever "
                    "can reach it may do everything";
  if (svc.access) out["session_policy"] = {{"lifetime_s", svc.access->sessions.policy().lifetime},
                                           {"idle_timeout_s", svc.access->sessions.policy().idle}};
  Response r = jsonResponse(200, out);
  r.headers.emplace_back("Cache-Control", "no-store");
  return r;
}

Response postMyPassword(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  if (!ctx.principal.signedIn()) throw ApiError(401, "unauthorized", "sign in to change your password");
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"old", "new"});
  const std::string old = stringField(body, "old"), fresh = stringField(body, "new");
  if (!acc.accounts.checkPassword(ctx.principal.name, old)) {
    auditEvent(svc, ctx, "password_change", "user " + ctx.principal.name, {{"reason", "wrong current password"}}, false);
    throw ApiError(403, "bad_credentials", "the current password is wrong");
  }
  try {
    acc.accounts.setPassword(ctx.principal.name, fresh);
  } catch (const db::AccountError& e) {
    accountError(e);
  }
  auditEvent(svc, ctx, "password_change", "user " + ctx.principal.name);
  // Every session ended with the change; this one gets a new one.
  const auto u = acc.accounts.findUser(ctx.principal.name);
  Response r = noContent();
  if (u && ctx.principal.via == "session")
    r.headers.emplace_back("Set-Cookie",
                           acc.sessionCookie(acc.sessions.create(*u, ctx.req.remote, ctx.req.header("user-agent"),
                                                                 db::unixNow()),
                                             ctx.req.tls));
  return r;
}

// ---- tokens ----

Response listTokens(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  if (!ctx.principal.signedIn()) throw ApiError(401, "unauthorized", "sign in to see your API tokens");
  json out = json::array();
  for (const auto& t : acc.sessions.listTokens(ctx.principal.id)) out.push_back(tokenJson(t));
  return jsonResponse(200, {{"tokens", out}});
}

Response postToken(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  if (!ctx.principal.signedIn()) throw ApiError(401, "unauthorized", "sign in to create an API token");
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"name"});
  auto u = acc.accounts.userById(ctx.principal.id);
  if (!u) throw ApiError(401, "unauthorized", "your account no longer exists");
  db::Sessions::NewToken t;
  try {
    t = acc.sessions.createToken(*u, stringField(body, "name"));
  } catch (const db::AccountError& e) {
    accountError(e);
  }
  auditEvent(svc, ctx, "token_create", "token " + std::to_string(t.info.id), {{"name", t.info.name}});
  json j = tokenJson(t.info);
  j["token"] = t.secret;
  Response r = jsonResponse(201, j);
  r.headers.emplace_back("Cache-Control", "no-store");
  return r;
}

Response deleteToken(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const long long id = ctx.idParam();
  auto t = acc.sessions.findToken(id);
  if (!t) throw ApiError(404, "not_found", "there is no token " + std::to_string(id));
  acc.sessions.revokeToken(id);
  auditEvent(svc, ctx, "token_revoke", "token " + std::to_string(id), {{"name", t->name}, {"owner", t->userName}});
  return noContent();
}

// ---- users and classes ----

Response listUsers(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  std::string cls;
  if (auto it = ctx.query.find("class"); it != ctx.query.end()) cls = it->second;
  const bool instructor = ctx.principal.signedIn() && ctx.principal.role == db::Role::instructor;
  if (instructor) {
    if (!cls.empty() && strcasecmp(cls.c_str(), ctx.principal.className.c_str()) != 0)
      throw ApiError(403, "forbidden", "an instructor sees only their class ('" + ctx.principal.className + "')");
    if (ctx.principal.className.empty()) return jsonResponse(200, {{"users", json::array()}});
    cls = ctx.principal.className;
  }
  json out = json::array();
  for (const auto& u : acc.accounts.listUsers(cls)) out.push_back(userJson(u));
  return jsonResponse(200, {{"users", out}});
}

Response postUser(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"name", "role", "class", "display_name", "password"});
  db::NewUser u;
  u.name = stringField(body, "name");
  u.role = roleField(body);
  u.className = stringField(body, "class", false);
  u.displayName = stringField(body, "display_name", false);
  checkInstructorScope(ctx, u.role, u.className);
  std::string password = stringField(body, "password", false);
  const bool generated = password.empty();
  if (generated) password = db::generatePassword();
  db::User added;
  try {
    added = acc.accounts.addUser(u, password);
  } catch (const db::AccountError& e) {
    accountError(e);
  }
  acc.usersChanged();
  auditEvent(svc, ctx, "user_add", "user " + added.name,
             {{"role", db::roleName(added.role)}, {"class", added.className}}, true, added.className);
  json j = userJson(added);
  if (generated) j["password"] = password;
  Response r = jsonResponse(201, j);
  r.headers.emplace_back("Cache-Control", "no-store");
  return r;
}

Response getUser(ApiServices& svc, RouteContext& ctx) {
  auto u = access(svc).accounts.findUser(ctx.params.at("name"));
  if (!u) throw ApiError(404, "not_found", "there is no user '" + ctx.params.at("name") + "'");
  return jsonResponse(200, userJson(*u));
}

Response patchUser(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const std::string name = ctx.params.at("name");
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"role", "class", "display_name"});
  std::optional<db::Role> role;
  std::optional<std::string> cls, display;
  if (body.contains("role")) role = roleField(body);
  if (body.contains("class")) {
    if (body["class"].is_null()) cls = "";
    else cls = stringField(body, "class");
  }
  if (body.contains("display_name")) display = stringField(body, "display_name");
  checkInstructorScope(ctx, role, cls);
  if (ctx.principal.signedIn() && ctx.principal.id > 0 && role && *role != db::Role::admin &&
      strcasecmp(name.c_str(), ctx.principal.name.c_str()) == 0 && ctx.principal.role == db::Role::admin &&
      acc.accounts.countAdmins() == 1)
    throw ApiError(409, "conflict", "you are the last admin; make another user admin first");
  db::User u;
  try {
    u = acc.accounts.updateUser(name, role, display, cls);
  } catch (const db::AccountError& e) {
    accountError(e);
  }
  json detail = json::object();
  if (role) detail["role"] = db::roleName(*role);
  if (cls) detail["class"] = *cls;
  if (display) detail["display_name"] = *display;
  auditEvent(svc, ctx, "user_change", "user " + u.name, detail, true, u.className);
  return jsonResponse(200, userJson(u));
}

Response deleteUser(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const std::string name = ctx.params.at("name");
  auto u = acc.accounts.findUser(name);
  if (!u) throw ApiError(404, "not_found", "there is no user '" + name + "'");
  checkInstructorScope(ctx, u->role, u->className);
  try {
    acc.accounts.removeUser(name);
  } catch (const db::AccountError& e) {
    accountError(e);
  }
  acc.usersChanged();
  auditEvent(svc, ctx, "user_remove", "user " + u->name, {{"role", db::roleName(u->role)}}, true, u->className);
  return noContent();
}

Response postUserPassword(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const std::string name = ctx.params.at("name");
  auto u = acc.accounts.findUser(name);
  if (!u) throw ApiError(404, "not_found", "there is no user '" + name + "'");
  checkInstructorScope(ctx, u->role, u->className);
  const json body = ctx.req.body.empty() ? json::object() : parseBody(ctx.req.body);
  checkKeys(body, {"password"});
  std::string password = stringField(body, "password", false);
  const bool generated = password.empty();
  if (generated) password = db::generatePassword();
  try {
    acc.accounts.setPassword(name, password);
  } catch (const db::AccountError& e) {
    accountError(e);
  }
  auditEvent(svc, ctx, "user_passwd", "user " + u->name, json::object(), true, u->className);
  json j = {{"user", u->name}, {"sessions_ended", true}};
  if (generated) j["password"] = password;
  Response r = jsonResponse(200, j);
  r.headers.emplace_back("Cache-Control", "no-store");
  return r;
}

Response listClasses(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const bool instructor = ctx.principal.signedIn() && ctx.principal.role == db::Role::instructor;
  json out = json::array();
  for (const auto& c : acc.accounts.listClasses()) {
    if (instructor && strcasecmp(c.name.c_str(), ctx.principal.className.c_str()) != 0) continue;
    out.push_back({{"name", c.name}, {"title", c.title}, {"members", c.members}, {"created_at", c.createdAt}});
  }
  return jsonResponse(200, {{"classes", out}});
}

Response postClass(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"name", "title"});
  db::ClassInfo c;
  try {
    c = acc.accounts.ensureClass(stringField(body, "name"), stringField(body, "title", false));
  } catch (const db::AccountError& e) {
    accountError(e);
  }
  auditEvent(svc, ctx, "class_add", "class " + c.name, {{"title", c.title}}, true, c.name);
  return jsonResponse(201, {{"name", c.name}, {"title", c.title}, {"members", c.members}, {"created_at", c.createdAt}});
}

}  // namespace rl::server
