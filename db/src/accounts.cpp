#include "robustlab/db/accounts.hpp"

#include "robustlab/db/credentials.hpp"
#include "robustlab/db/sqlite.hpp"
#include "user_row.hpp"

namespace rl::db {

namespace {

using detail::kUserColumns;
using detail::readUser;

AccountError badInput(const std::string& what) { return AccountError(AccountError::Kind::bad_input, what); }

void checkDisplayName(const std::string& d) {
  if (d.size() > 100) throw badInput("a display name may have at most 100 bytes");
  for (unsigned char c : d)
    if (c < 0x20 || c == 0x7f) throw badInput("a display name may not contain control characters");
}

std::optional<User> userWhere(sqlite3* db, const char* where, const std::string& key) {
  Stmt s(db, std::string("SELECT ") + kUserColumns + " FROM users WHERE " + where);
  s.bind(1, key);
  if (!s.step()) return std::nullopt;
  return readUser(s);
}

// Creates the class when missing; returns its name as first written (names are case-insensitive).
std::string ensureClassIn(sqlite3* db, const std::string& name, std::string_view title) {
  Stmt s(db, "INSERT INTO classes (name, title, created_at) VALUES (?, ?, ?) ON CONFLICT(name) DO NOTHING");
  s.bind(1, name).bind(2, std::string(title)).bind(3, isoNow());
  s.run();
  if (!title.empty()) {
    Stmt t(db, "UPDATE classes SET title = ? WHERE name = ?");
    t.bind(1, std::string(title)).bind(2, name);
    t.run();
  }
  Stmt c(db, "SELECT name FROM classes WHERE name = ?");
  c.bind(1, name);
  return c.step() ? c.text(0) : name;
}

long long adminsIn(sqlite3* db) {
  Stmt s(db, "SELECT count(*) FROM users WHERE role = 'admin'");
  return s.step() ? s.i64(0) : 0;
}

}  // namespace

std::string_view roleName(Role r) {
  switch (r) {
    case Role::admin: return "admin";
    case Role::instructor: return "instructor";
    case Role::student: return "student";
    case Role::observer: return "observer";
  }
  return "observer";
}

std::optional<Role> parseRole(std::string_view s) {
  for (Role r : {Role::admin, Role::instructor, Role::student, Role::observer})
    if (roleName(r) == s) return r;
  return std::nullopt;
}

const std::vector<std::string>& roleNames() {
  static const std::vector<std::string> names = {"admin", "instructor", "student", "observer"};
  return names;
}

std::string Accounts::nameProblem(std::string_view name, std::string_view what) {
  const std::string w(what);
  if (name.empty() || name.size() > 64) return "a " + w + " name needs 1 to 64 characters";
  auto ok = [](unsigned char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
           c == '-' || c == '@';
  };
  const unsigned char first = static_cast<unsigned char>(name.front());
  if (!((first >= 'a' && first <= 'z') || (first >= 'A' && first <= 'Z') || (first >= '0' && first <= '9')))
    return "a " + w + " name starts with a letter or a digit";
  for (unsigned char c : name)
    if (!ok(c)) return "a " + w + " name may hold only letters, digits and . _ - @";
  return "";
}

User Accounts::addUser(const NewUser& u, std::string_view password) {
  if (auto p = nameProblem(u.name, "user"); !p.empty()) throw badInput("user name '" + u.name + "': " + p);
  if (!u.className.empty())
    if (auto p = nameProblem(u.className, "class"); !p.empty()) throw badInput("class '" + u.className + "': " + p);
  if (auto p = passwordProblem(password); !p.empty()) throw badInput(p);
  const std::string display = u.displayName.empty() ? u.name : u.displayName;
  checkDisplayName(display);
  // Hash outside the lock: it takes ~0.1 s and 64 MiB.
  const std::string hash = hashPassword(password);
  return db_.write([&](sqlite3* db) {
    Transaction tx(db);
    if (userWhere(db, "name = ?1", u.name))
      throw AccountError(AccountError::Kind::conflict, "there is already a user '" + u.name + "'");
    const std::string cls = u.className.empty() ? std::string() : ensureClassIn(db, u.className, {});
    const std::string now = isoNow();
    Stmt s(db,
           "INSERT INTO users (name, display_name, role, class, password_hash, created_at, password_changed_at) "
           "VALUES (?, ?, ?, ?, ?, ?, ?)");
    s.bind(1, u.name).bind(2, display).bind(3, std::string(roleName(u.role)));
    if (cls.empty()) s.bindNull(4);
    else s.bind(4, cls);
    s.bind(5, hash).bind(6, now).bind(7, now);
    s.run();
    auto added = userWhere(db, "id = ?1", std::to_string(sqlite3_last_insert_rowid(db)));
    tx.commit();
    return *added;
  });
}

std::optional<User> Accounts::findUser(std::string_view name) {
  return db_.read([&](sqlite3* db) { return userWhere(db, "name = ?1", std::string(name)); });
}

std::optional<User> Accounts::userById(long long id) {
  return db_.read([&](sqlite3* db) { return userWhere(db, "id = ?1", std::to_string(id)); });
}

std::vector<User> Accounts::listUsers(std::string_view className) {
  return db_.read([&](sqlite3* db) {
    Stmt s(db, std::string("SELECT ") + kUserColumns +
                   " FROM users WHERE (?1 = '' OR class = ?1 COLLATE NOCASE) ORDER BY name COLLATE NOCASE");
    s.bind(1, std::string(className));
    std::vector<User> out;
    while (s.step()) out.push_back(readUser(s));
    return out;
  });
}

User Accounts::updateUser(std::string_view name, std::optional<Role> role, std::optional<std::string> displayName,
                          std::optional<std::string> className) {
  if (displayName) checkDisplayName(*displayName);
  if (className && !className->empty())
    if (auto p = nameProblem(*className, "class"); !p.empty()) throw badInput("class '" + *className + "': " + p);
  return db_.write([&](sqlite3* db) {
    Transaction tx(db);
    auto u = userWhere(db, "name = ?1", std::string(name));
    if (!u) throw AccountError(AccountError::Kind::not_found, "there is no user '" + std::string(name) + "'");
    if (role && *role != Role::admin && u->role == Role::admin && adminsIn(db) == 1)
      throw AccountError(AccountError::Kind::conflict,
                         "'" + u->name + "' is the last admin; make another user admin first");
    if (role) {
      Stmt s(db, "UPDATE users SET role = ? WHERE id = ?");
      s.bind(1, std::string(roleName(*role))).bind(2, u->id);
      s.run();
    }
    if (displayName) {
      Stmt s(db, "UPDATE users SET display_name = ? WHERE id = ?");
      s.bind(1, displayName->empty() ? u->name : *displayName).bind(2, u->id);
      s.run();
    }
    if (className) {
      const std::string cls = className->empty() ? std::string() : ensureClassIn(db, *className, {});
      Stmt s(db, "UPDATE users SET class = ? WHERE id = ?");
      if (cls.empty()) s.bindNull(1);
      else s.bind(1, cls);
      s.bind(2, u->id);
      s.run();
    }
    auto out = userWhere(db, "id = ?1", std::to_string(u->id));
    tx.commit();
    return *out;
  });
}

void Accounts::setPassword(std::string_view name, std::string_view password) {
  if (auto p = passwordProblem(password); !p.empty()) throw badInput(p);
  const std::string hash = hashPassword(password);
  db_.write([&](sqlite3* db) {
    Transaction tx(db);
    auto u = userWhere(db, "name = ?1", std::string(name));
    if (!u) throw AccountError(AccountError::Kind::not_found, "there is no user '" + std::string(name) + "'");
    Stmt s(db, "UPDATE users SET password_hash = ?, password_changed_at = ? WHERE id = ?");
    s.bind(1, hash).bind(2, isoNow()).bind(3, u->id);
    s.run();
    // A new password ends every session of the user (their API tokens stay).
    Stmt d(db, "DELETE FROM sessions WHERE user_id = ?");
    d.bind(1, u->id);
    d.run();
    tx.commit();
  });
}

bool Accounts::removeUser(std::string_view name) {
  return db_.write([&](sqlite3* db) {
    Transaction tx(db);
    auto u = userWhere(db, "name = ?1", std::string(name));
    if (!u) return false;
    if (u->role == Role::admin && adminsIn(db) == 1) {
      Stmt others(db, "SELECT count(*) FROM users");
      if (others.step() && others.i64(0) > 1)
        throw AccountError(AccountError::Kind::conflict,
                           "'" + u->name + "' is the last admin; make another user admin first");
    }
    Stmt s(db, "DELETE FROM users WHERE id = ?");
    s.bind(1, u->id);
    s.run();
    tx.commit();
    return true;
  });
}

std::optional<User> Accounts::checkPassword(std::string_view name, std::string_view password) {
  std::string hash;
  auto u = db_.read([&](sqlite3* db) -> std::optional<User> {
    Stmt s(db, std::string("SELECT ") + kUserColumns + ", password_hash FROM users WHERE name = ?");
    s.bind(1, std::string(name));
    if (!s.step()) return std::nullopt;
    hash = s.text(6);
    return readUser(s);
  });
  if (!u) {
    burnPasswordCheck(password);
    return std::nullopt;
  }
  if (!verifyPassword(hash, password)) return std::nullopt;
  return u;
}

long long Accounts::countUsers() {
  return db_.read([](sqlite3* db) {
    Stmt s(db, "SELECT count(*) FROM users");
    return s.step() ? s.i64(0) : 0LL;
  });
}

long long Accounts::countAdmins() {
  return db_.read([](sqlite3* db) { return adminsIn(db); });
}

Accounts::FirstAdmin Accounts::ensureAdmin(const std::string& name, const std::string& password) {
  FirstAdmin out;
  if (countAdmins() > 0) return out;
  out.generated = password.empty();
  out.password = out.generated ? generatePassword() : password;
  if (auto existing = findUser(name)) {
    // The name is taken by a non-admin: refuse rather than promote silently.
    throw AccountError(AccountError::Kind::conflict, "there is no admin yet, but user '" + existing->name +
                                                         "' exists with role " + std::string(roleName(existing->role)) +
                                                         "; choose another name for the first admin");
  }
  addUser({name, "", Role::admin, ""}, out.password);
  out.created = true;
  if (!out.generated) out.password.clear();
  return out;
}

std::vector<ClassInfo> Accounts::listClasses() {
  return db_.read([](sqlite3* db) {
    Stmt s(db,
           "SELECT c.name, c.title, c.created_at, (SELECT count(*) FROM users u WHERE u.class = c.name COLLATE NOCASE) "
           "FROM classes c ORDER BY c.name COLLATE NOCASE");
    std::vector<ClassInfo> out;
    while (s.step()) out.push_back({s.text(0), s.text(1), s.text(2), s.i64(3)});
    return out;
  });
}

std::optional<ClassInfo> Accounts::findClass(std::string_view name) {
  for (auto& c : listClasses())
    if (sqlite3_stricmp(c.name.c_str(), std::string(name).c_str()) == 0) return c;
  return std::nullopt;
}

ClassInfo Accounts::ensureClass(std::string_view name, std::string_view title) {
  if (auto p = nameProblem(name, "class"); !p.empty()) throw badInput("class '" + std::string(name) + "': " + p);
  if (title.size() > 200) throw badInput("a class title may have at most 200 bytes");
  db_.write([&](sqlite3* db) { ensureClassIn(db, std::string(name), title); });
  return *findClass(name);
}

}  // namespace rl::db
