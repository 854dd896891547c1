// A row of the users table as User (accounts.cpp, sessions.cpp): the columns to select and
// the reader of a statement positioned on such a row.
#pragma once

#include "robustlab/db/accounts.hpp"
#include "robustlab/db/sqlite.hpp"

namespace rl::db::detail {

inline constexpr const char* kUserColumns = "id, name, display_name, role, COALESCE(class, ''), created_at";

inline User readUser(Stmt& s) {
  User u;
  u.id = s.i64(0);
  u.name = s.text(1);
  u.displayName = s.text(2);
  u.role = parseRole(s.text(3)).value_or(Role::observer);  // the table's CHECK allows only the four roles
  u.className = s.text(4);
  u.createdAt = s.text(5);
  return u;
}

}  // namespace rl::db::detail
