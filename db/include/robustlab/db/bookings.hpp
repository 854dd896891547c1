// The arm's calendar (db/src/bookings.cpp; migration "0019-hardware-bookings"):
// slots an instructor publishes, each held by at most one user, and a queue of
// users waiting for the next free slot. Times are Unix seconds; a slot is
// [starts, ends). The rules on who may book what live in the server
// (server/src/handlers_bookings.cpp); this store only keeps the calendar
// consistent (no overlapping slots, one holder per slot, each change one
// transaction).
#pragma once

#include "robustlab/db/accounts.hpp"

#include <optional>
#include <string>
#include <vector>

namespace rl::db {

struct Slot {
  long long id = 0;
  double starts = 0, ends = 0;
  std::string className;        // "" = open to every class
  long long holderId = 0;       // 0 = free
  std::string holder, holderDisplay, holderClass;
  std::string createdBy;
};

struct QueueEntry {
  long long userId = 0;
  std::string user, displayName, className;
  double joined = 0;
};

class Bookings {
 public:
  explicit Bookings(Database& db) : db_(db) {}

  // Consecutive slots of `length` s covering [from, to) (a last partial slot is
  // dropped). AccountError when one would overlap an existing slot (naming it),
  // when the range is empty or in the past, or longer than 31 days.
  std::vector<Slot> publish(double from, double to, double length, const std::string& className, const User& by,
                            double now);
  // Slots that end after `from` and start before `to`, by start time.
  std::vector<Slot> list(double from, double to);
  std::optional<Slot> find(long long id);
  // The slot that contains `t`.
  std::optional<Slot> at(double t);
  bool remove(long long id);

  // Sets the holder if the slot is free and has not ended; AccountError
  // (conflict) naming the holder otherwise.
  Slot book(long long id, const User& u, double now);
  // Frees the slot; false when it was not held.
  bool release(long long id);
  // Future or current slots held by the user.
  std::vector<Slot> heldBy(long long userId, double now);

  // Queue: position (1-based) of the user; joining twice keeps the first place.
  int joinQueue(const User& u, double now);
  bool leaveQueue(long long userId);
  std::vector<QueueEntry> queue();
  // Gives each free slot that has not ended (earliest first) to the first
  // queued user allowed on it (`allowed(user, slot)`), and removes them from
  // the queue. Returns the slots given.
  template <class Allowed>
  std::vector<Slot> assignFromQueue(double now, Allowed allowed) {
    std::vector<Slot> given;
    for (;;) {
      auto q = queue();
      if (q.empty()) break;
      bool any = false;
      for (const auto& s : list(now, now + 366 * 86400.0)) {
        if (s.holderId) continue;
        for (const auto& e : q) {
          if (!allowed(e, s)) continue;
          if (assign(s.id, e.userId, now)) {
            given.push_back(*find(s.id));
            any = true;
          }
          break;
        }
        if (any) break;
      }
      if (!any) break;
    }
    return given;
  }

 private:
  // Holder := user and out of the queue, in one transaction, if still free.
  bool assign(long long slotId, long long userId, double now);
  Database& db_;
};

// "2026-12-14T18:41:26Z" (UTC, whole seconds) and back; the parser takes
// "YYYY-MM-DDTHH:MM[:SS[.fff]]" with "Z" or "±HH:MM" (nullopt otherwise).
std::string isoFromUnix(double t);
std::optional<double> unixFromIso(const std::string& s);

}  // namespace rl::db
