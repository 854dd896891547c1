#include "robustlab/db/bookings.hpp"

#include "robustlab/db/sqlite.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace rl::db {

namespace {

constexpr const char* kSlotSelect =
    "SELECT s.id, s.starts, s.ends, s.class, COALESCE(s.holder_id, 0), COALESCE(u.name, ''), "
    "COALESCE(u.display_name, ''), COALESCE(u.class, ''), s.created_by FROM hw_slots s "
    "LEFT JOIN users u ON u.id = s.holder_id";

Slot readSlot(Stmt& s) {
  Slot out;
  out.id = s.i64(0);
  out.starts = s.f64(1);
  out.ends = s.f64(2);
  out.className = s.text(3);
  out.holderId = s.i64(4);
  out.holder = s.text(5);
  out.holderDisplay = s.text(6);
  out.holderClass = s.text(7);
  out.createdBy = s.text(8);
  return out;
}

std::optional<Slot> slotWhere(sqlite3* db, const std::string& where, double a) {
  Stmt s(db, std::string(kSlotSelect) + " WHERE " + where);
  s.bind(1, a);
  if (!s.step()) return std::nullopt;
  return readSlot(s);
}

AccountError conflict(const std::string& w) { return AccountError(AccountError::Kind::conflict, w); }

}  // namespace

std::string isoFromUnix(double t) {
  const std::time_t secs = static_cast<std::time_t>(std::floor(t));
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::optional<double> unixFromIso(const std::string& s) {
  int Y = 0, M = 0, D = 0, h = 0, m = 0, n = 0;
  if (std::sscanf(s.c_str(), "%4d-%2d-%2dT%2d:%2d%n", &Y, &M, &D, &h, &m, &n) != 5 || n != 16) return std::nullopt;
  double sec = 0;
  std::size_t i = 16;
  if (i < s.size() && s[i] == ':') {
    if (i + 3 > s.size() || !std::isdigit(static_cast<unsigned char>(s[i + 1])) ||
        !std::isdigit(static_cast<unsigned char>(s[i + 2])))
      return std::nullopt;
    sec = (s[i + 1] - '0') * 10 + (s[i + 2] - '0');
    i += 3;
    if (i < s.size() && s[i] == '.') {
      double frac = 0.1;
      ++i;
      if (i >= s.size() || !std::isdigit(static_cast<unsigned char>(s[i]))) return std::nullopt;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) {
        sec += (s[i] - '0') * frac;
        frac /= 10;
        ++i;
      }
    }
  }
  int offset = 0;
  if (i < s.size() && s[i] == 'Z' && i + 1 == s.size()) {
  } else if (i + 6 == s.size() && (s[i] == '+' || s[i] == '-') && s[i + 3] == ':') {
    int oh = 0, om = 0;
    if (std::sscanf(s.c_str() + i + 1, "%2d:%2d", &oh, &om) != 2 || oh > 23 || om > 59) return std::nullopt;
    offset = (s[i] == '+' ? 1 : -1) * (oh * 3600 + om * 60);
  } else {
    return std::nullopt;
  }
  if (M < 1 || M > 12 || D < 1 || D > 31 || h > 23 || m > 59 || sec >= 61) return std::nullopt;
  std::tm tm{};
  tm.tm_year = Y - 1900;
  tm.tm_mon = M - 1;
  tm.tm_mday = D;
  tm.tm_hour = h;
  tm.tm_min = m;
  const std::time_t t = timegm(&tm);
  // timegm normalises (Feb 30 → Mar 2); refuse dates that do not exist.
  std::tm back{};
  gmtime_r(&t, &back);
  if (back.tm_mday != D || back.tm_mon != M - 1) return std::nullopt;
  return static_cast<double>(t) + sec - offset;
}

std::vector<Slot> Bookings::publish(double from, double to, double length, const std::string& className,
                                    const User& by, double now) {
  if (!(length >= 60) || length > 24 * 3600)
    throw AccountError(AccountError::Kind::bad_input, "a slot lasts from 1 minute to 24 hours");
  if (!(to > from)) throw AccountError(AccountError::Kind::bad_input, "'to' must be after 'from'");
  if (to <= now) throw AccountError(AccountError::Kind::bad_input, "the slots would all be in the past");
  if (to - from > 31 * 86400.0) throw AccountError(AccountError::Kind::bad_input, "publish at most 31 days at once");
  const long long count = static_cast<long long>(std::floor((to - from) / length + 1e-9));
  if (count < 1) throw AccountError(AccountError::Kind::bad_input, "the range is shorter than one slot");
  return db_.write([&](sqlite3* db) {
    Transaction tx(db);
    {
      Stmt s(db, std::string(kSlotSelect) + " WHERE s.ends > ?1 AND s.starts < ?2 ORDER BY s.starts LIMIT 1");
      s.bind(1, from).bind(2, from + count * length);
      if (s.step()) {
        const Slot o = readSlot(s);
        throw conflict("the new slots would overlap slot " + std::to_string(o.id) + " (" + isoFromUnix(o.starts) +
                       " to " + isoFromUnix(o.ends) + "); delete it or choose another range");
      }
    }
    Stmt ins(db, "INSERT INTO hw_slots (starts, ends, class, created_by, created_at) VALUES (?, ?, ?, ?, ?)");
    std::vector<long long> ids;
    for (long long i = 0; i < count; ++i) {
      const double a = from + static_cast<double>(i) * length;
      if (a + length <= now) continue;  // already over
      ins.bind(1, a).bind(2, a + length).bind(3, className).bind(4, by.name).bind(5, isoNow());
      ins.run();
      ids.push_back(sqlite3_last_insert_rowid(db));
    }
    std::vector<Slot> out;
    for (long long id : ids) out.push_back(*slotWhere(db, "s.id = ?1", static_cast<double>(id)));
    tx.commit();
    return out;
  });
}

std::vector<Slot> Bookings::list(double from, double to) {
  return db_.read([&](sqlite3* db) {
    Stmt s(db, std::string(kSlotSelect) + " WHERE s.ends > ?1 AND s.starts < ?2 ORDER BY s.starts");
    s.bind(1, from).bind(2, to);
    std::vector<Slot> out;
    while (s.step()) out.push_back(readSlot(s));
    return out;
  });
}

std::optional<Slot> Bookings::find(long long id) {
  return db_.read([&](sqlite3* db) { return slotWhere(db, "s.id = ?1", static_cast<double>(id)); });
}

std::optional<Slot> Bookings::at(double t) {
  return db_.read([&](sqlite3* db) { return slotWhere(db, "s.starts <= ?1 AND s.ends > ?1", t); });
}

bool Bookings::remove(long long id) {
  return db_.write([&](sqlite3* db) {
    Stmt d(db, "DELETE FROM hw_slots WHERE id = ?");
    d.bind(1, id);
    d.run();
    return sqlite3_changes(db) > 0;
  });
}

Slot Bookings::book(long long id, const User& u, double now) {
  return db_.write([&](sqlite3* db) {
    Transaction tx(db);
    auto s = slotWhere(db, "s.id = ?1", static_cast<double>(id));
    if (!s) throw AccountError(AccountError::Kind::not_found, "there is no slot " + std::to_string(id));
    if (s->ends <= now) throw conflict("slot " + std::to_string(id) + " has ended");
    if (s->holderId == u.id) return *s;
    if (s->holderId) throw conflict("slot " + std::to_string(id) + " is booked by " + s->holderDisplay);
    Stmt w(db, "UPDATE hw_slots SET holder_id = ?, booked_at = ? WHERE id = ? AND holder_id IS NULL");
    w.bind(1, u.id).bind(2, isoNow()).bind(3, id);
    w.run();
    Stmt q(db, "DELETE FROM hw_queue WHERE user_id = ?");
    q.bind(1, u.id);
    q.run();
    auto out = slotWhere(db, "s.id = ?1", static_cast<double>(id));
    tx.commit();
    return *out;
  });
}

bool Bookings::release(long long id) {
  return db_.write([&](sqlite3* db) {
    Stmt w(db, "UPDATE hw_slots SET holder_id = NULL, booked_at = NULL WHERE id = ? AND holder_id IS NOT NULL");
    w.bind(1, id);
    w.run();
    return sqlite3_changes(db) > 0;
  });
}

std::vector<Slot> Bookings::heldBy(long long userId, double now) {
  return db_.read([&](sqlite3* db) {
    Stmt s(db, std::string(kSlotSelect) + " WHERE s.holder_id = ?1 AND s.ends > ?2 ORDER BY s.starts");
    s.bind(1, userId).bind(2, now);
    std::vector<Slot> out;
    while (s.step()) out.push_back(readSlot(s));
    return out;
  });
}

int Bookings::joinQueue(const User& u, double now) {
  return db_.write([&](sqlite3* db) {
    Transaction tx(db);
    Stmt ins(db, "INSERT INTO hw_queue (user_id, joined) VALUES (?, ?) ON CONFLICT(user_id) DO NOTHING");
    ins.bind(1, u.id).bind(2, now);
    ins.run();
    Stmt pos(db, "SELECT count(*) FROM hw_queue WHERE joined <= (SELECT joined FROM hw_queue WHERE user_id = ?)");
    pos.bind(1, u.id);
    const int p = pos.step() ? static_cast<int>(pos.i64(0)) : 0;
    tx.commit();
    return p;
  });
}

bool Bookings::leaveQueue(long long userId) {
  return db_.write([&](sqlite3* db) {
    Stmt d(db, "DELETE FROM hw_queue WHERE user_id = ?");
    d.bind(1, userId);
    d.run();
    return sqlite3_changes(db) > 0;
  });
}

std::vector<QueueEntry> Bookings::queue() {
  return db_.read([](sqlite3* db) {
    Stmt s(db,
           "SELECT q.user_id, u.name, u.display_name, COALESCE(u.class, ''), q.joined FROM hw_queue q "
           "JOIN users u ON u.id = q.user_id ORDER BY q.joined, q.user_id");
    std::vector<QueueEntry> out;
    while (s.step()) out.push_back({s.i64(0), s.text(1), s.text(2), s.text(3), s.f64(4)});
    return out;
  });
}

bool Bookings::assign(long long slotId, long long userId, double now) {
  return db_.write([&](sqlite3* db) {
    Transaction tx(db);
    Stmt w(db, "UPDATE hw_slots SET holder_id = ?, booked_at = ? WHERE id = ? AND holder_id IS NULL AND ends > ?");
    w.bind(1, userId).bind(2, isoNow()).bind(3, slotId).bind(4, now);
    w.run();
    if (sqlite3_changes(db) != 1) return false;
    Stmt q(db, "DELETE FROM hw_queue WHERE user_id = ?");
    q.bind(1, userId);
    q.run();
    tx.commit();
    return true;
  });
}

}  // namespace rl::db
