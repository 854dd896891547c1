// The arm's calendar: GET/POST /api/slots, DELETE /api/slots/{id},
// POST/DELETE /api/slots/{id}/booking, POST/DELETE /api/hardware/queue
// (docs/api.md, "Hardware sessions").
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/db/bookings.hpp"
#include "robustlab/server/access.hpp"
#include "robustlab/server/arm_schedule.hpp"

#include <cmath>
#include <strings.h>

namespace rl::server {

using nlohmann::json;

namespace {

Access& access(ApiServices& svc) {
  if (!svc.access) throw ApiError(404, "not_found", "this labd has no accounts");
  return *svc.access;
}

double timeField(const json& body, const std::string& key) {
  if (!body.contains(key)) throw ApiError(400, "bad_request", "'" + key + "' is missing (ISO 8601 UTC, e.g. 2026-12-14T14:00:00Z)");
  if (!body[key].is_string()) throw ApiError(400, "wrong_type", "'" + key + "' must be an ISO 8601 time string");
  auto t = db::unixFromIso(body[key].get<std::string>());
  if (!t)
    throw ApiError(400, "bad_request", "'" + key + "'='" + body[key].get<std::string>() +
                                           "' is not a time; use ISO 8601 with a zone, e.g. 2026-12-14T14:00:00Z");
  return *t;
}

json slotJson(const db::Slot& s, const RouteContext& ctx, double now) {
  const char* state = s.ends <= now ? "past" : (s.starts <= now ? "now" : "upcoming");
  return {{"id", s.id},
          {"start", db::isoFromUnix(s.starts)},
          {"end", db::isoFromUnix(s.ends)},
          {"class", s.className.empty() ? json() : json(s.className)},
          {"state", state},
          {"holder", s.holderId ? json{{"name", s.holder}, {"display_name", s.holderDisplay}} : json()},
          {"mine", ctx.principal.signedIn() && s.holderId == ctx.principal.id},
          {"created_by", s.createdBy}};
}

Response noContent() {
  Response r;
  r.status = 204;
  r.contentType.clear();
  return r;
}

db::User asker(Access& acc, const RouteContext& ctx) {
  if (!ctx.principal.signedIn()) throw ApiError(401, "unauthorized", "sign in to book the arm");
  auto u = acc.accounts.userById(ctx.principal.id);
  if (!u) throw ApiError(401, "unauthorized", "your account no longer exists");
  return *u;
}

[[noreturn]] void accountError(const db::AccountError& e) {
  if (e.kind() == db::AccountError::Kind::not_found) throw ApiError(404, "not_found", e.what());
  if (e.kind() == db::AccountError::Kind::conflict) throw ApiError(409, "conflict", e.what());
  throw ApiError(400, "bad_request", e.what());
}

}  // namespace

Response listSlots(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const double now = db::unixNow();
  double from = now - 86400, to = now + 14 * 86400.0;
  if (auto it = ctx.query.find("from"); it != ctx.query.end() && !it->second.empty()) {
    auto t = db::unixFromIso(it->second);
    if (!t) throw ApiError(400, "bad_request", "'from'='" + it->second + "' is not an ISO 8601 time");
    from = *t;
  }
  if (auto it = ctx.query.find("to"); it != ctx.query.end() && !it->second.empty()) {
    auto t = db::unixFromIso(it->second);
    if (!t) throw ApiError(400, "bad_request", "'to'='" + it->second + "' is not an ISO 8601 time");
    to = *t;
  }
  if (!(to > from) || to - from > 62 * 86400.0)
    throw ApiError(400, "out_of_range", "the window 'from'..'to' must be positive and at most 62 days");
  json slots = json::array();
  for (const auto& s : acc.bookings.list(from, to)) slots.push_back(slotJson(s, ctx, now));
  json queue = json::array();
  int pos = 0;
  for (const auto& q : acc.bookings.queue())
    queue.push_back({{"position", ++pos},
                     {"name", q.user},
                     {"display_name", q.displayName},
                     {"since", db::isoFromUnix(q.joined)},
                     {"mine", ctx.principal.signedIn() && q.userId == ctx.principal.id}});
  const Decision book = ctx.decide(Action::book_hardware), manage = ctx.decide(Action::manage_slots);
  return jsonResponse(200, {{"now", db::isoFromUnix(now)},
                            {"slots", slots},
                            {"queue", queue},
                            {"max_bookings", ArmSchedule::kMaxBookings},
                            {"you", {{"book", book.allowed}, {"manage", manage.allowed}}}});
}

Response postSlots(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"from", "to", "length_minutes", "class"});
  const double from = timeField(body, "from"), to = timeField(body, "to");
  if (!body.contains("length_minutes") || !body["length_minutes"].is_number())
    throw ApiError(400, "bad_request", "'length_minutes' (a number, 1 to 1440) is missing");
  const double minutes = body["length_minutes"].get<double>();
  std::string cls;
  if (body.contains("class") && !body["class"].is_null()) {
    if (!body["class"].is_string()) throw ApiError(400, "wrong_type", "'class' must be a class name or null");
    cls = body["class"].get<std::string>();
    if (!acc.accounts.findClass(cls)) throw ApiError(400, "bad_request", "there is no class '" + cls + "'");
  }
  if (ctx.principal.signedIn() && ctx.principal.role == db::Role::instructor && !cls.empty() &&
      strcasecmp(cls.c_str(), ctx.principal.className.c_str()) != 0)
    throw ApiError(403, "forbidden", "an instructor publishes slots for their class ('" + ctx.principal.className + "') or for everyone");
  db::User by;
  by.name = ctx.principal.signedIn() ? ctx.principal.name : "local";
  std::vector<db::Slot> made;
  try {
    made = acc.bookings.publish(from, to, minutes * 60, cls, by, db::unixNow());
  } catch (const db::AccountError& e) {
    accountError(e);
  }
  auditEvent(svc, ctx, "slots_publish", made.empty() ? "slots" : "slots " + std::to_string(made.front().id) + "-" + std::to_string(made.back().id),
             {{"from", db::isoFromUnix(from)}, {"to", db::isoFromUnix(to)}, {"length_minutes", minutes}, {"count", made.size()}}, true, cls);
  const double now = db::unixNow();
  json out = json::array();
  for (const auto& s : made) out.push_back(slotJson(s, ctx, now));
  return jsonResponse(201, {{"slots", out}});
}

Response deleteSlot(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const long long id = ctx.idParam();
  auto s = acc.bookings.find(id);
  if (!s) throw ApiError(404, "not_found", "there is no slot " + std::to_string(id));
  acc.bookings.remove(id);
  auditEvent(svc, ctx, "slot_delete", "slot " + std::to_string(id),
             {{"start", db::isoFromUnix(s->starts)}, {"holder", s->holder}}, true, s->holderClass);
  return noContent();
}

Response postBooking(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const long long id = ctx.idParam();
  const db::User me = asker(acc, ctx);
  const double now = db::unixNow();
  auto s = acc.bookings.find(id);
  if (!s) throw ApiError(404, "not_found", "there is no slot " + std::to_string(id));
  if (me.role == db::Role::student) {
    if (!s->className.empty() && strcasecmp(s->className.c_str(), me.className.c_str()) != 0)
      throw ApiError(403, "forbidden", "slot " + std::to_string(id) + " is for class '" + s->className + "'");
    if (static_cast<int>(acc.bookings.heldBy(me.id, now).size()) >= ArmSchedule::kMaxBookings && s->holderId != me.id)
      throw ApiError(409, "conflict", "you hold " + std::to_string(ArmSchedule::kMaxBookings) +
                                          " slots already (the most at once); cancel one first");
  }
  db::Slot booked;
  try {
    booked = acc.bookings.book(id, me, now);
  } catch (const db::AccountError& e) {
    auditEvent(svc, ctx, "booking", "slot " + std::to_string(id), {{"reason", e.what()}}, false);
    accountError(e);
  }
  auditEvent(svc, ctx, "booking", "slot " + std::to_string(id), {{"start", db::isoFromUnix(booked.starts)}});
  return jsonResponse(200, slotJson(booked, ctx, now));
}

Response deleteBooking(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const long long id = ctx.idParam();
  auto s = acc.bookings.find(id);
  if (!s) throw ApiError(404, "not_found", "there is no slot " + std::to_string(id));
  if (!s->holderId) throw ApiError(409, "conflict", "slot " + std::to_string(id) + " is not booked");
  acc.bookings.release(id);
  auditEvent(svc, ctx, "booking_cancel", "slot " + std::to_string(id),
             {{"holder", s->holder}, {"start", db::isoFromUnix(s->starts)}}, true, s->holderClass);
  // The queue's first may take it at once.
  if (svc.schedule) svc.schedule->tick(db::unixNow());
  return noContent();
}

Response postQueue(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const db::User me = asker(acc, ctx);
  const double now = db::unixNow();
  if (me.role == db::Role::student && static_cast<int>(acc.bookings.heldBy(me.id, now).size()) >= ArmSchedule::kMaxBookings)
    throw ApiError(409, "conflict", "you hold " + std::to_string(ArmSchedule::kMaxBookings) + " slots already; the queue is for the next free one");
  const int pos = acc.bookings.joinQueue(me, now);
  auditEvent(svc, ctx, "queue_join", "queue", {{"position", pos}});
  if (svc.schedule) svc.schedule->tick(now);
  // Given a slot at once, or still waiting.
  json out = {{"position", nullptr}, {"slot", nullptr}};
  bool queued = false;
  int p = 0;
  for (const auto& q : acc.bookings.queue()) {
    ++p;
    if (q.userId == me.id) {
      out["position"] = p;
      queued = true;
    }
  }
  if (!queued) {
    const auto held = acc.bookings.heldBy(me.id, now);
    if (!held.empty()) out["slot"] = slotJson(held.back(), ctx, now);
  }
  return jsonResponse(200, out);
}

Response deleteQueue(ApiServices& svc, RouteContext& ctx) {
  Access& acc = access(svc);
  const db::User me = asker(acc, ctx);
  if (acc.bookings.leaveQueue(me.id)) auditEvent(svc, ctx, "queue_leave", "queue");
  return noContent();
}

}  // namespace rl::server
