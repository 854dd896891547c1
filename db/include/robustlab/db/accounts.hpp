// Users and classes (db/src/accounts.cpp), in the lab's SQLite database
// (migration "0016-accounts"; docs/server.md, "Accounts").
//
//   users   — name (unique, case-insensitive), display name, role, class,
//             Argon2id password hash (credentials.hpp)
//   classes — name (unique, case-insensitive) and title; a class is created
//             when a user is first put in it
//
// Roles: admin (users, settings), instructor (a class: its students, exercises,
// grades, hardware calendar), student, observer (read-only). The permission
// table of the server (server/src/permissions.cpp) decides what each may do.
#pragma once

#include "robustlab/db/database.hpp"

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rl::db {

enum class Role { admin, instructor, student, observer };

std::string_view roleName(Role r);
std::optional<Role> parseRole(std::string_view s);
// "admin, instructor, student, observer"
const std::vector<std::string>& roleNames();

// Bad input to the account store (unknown user, duplicate name, weak
// password…): the message names what was wrong and what is allowed.
class AccountError : public std::runtime_error {
 public:
  enum class Kind { bad_input, not_found, conflict };
  AccountError(Kind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

struct User {
  long long id = 0;
  std::string name, displayName;
  Role role = Role::student;
  std::string className;  // "" when in no class
  std::string createdAt;
};

struct NewUser {
  std::string name, displayName;  // displayName "" → name
  Role role = Role::student;
  std::string className;
};

struct ClassInfo {
  std::string name, title, createdAt;
  long long members = 0;
};

class Accounts {
 public:
  explicit Accounts(Database& db) : db_(db) {}

  // Throws AccountError: a bad name (allowed: 1–64 of A–Z a–z 0–9 . _ - @, starting
  // with a letter or digit), a taken name, a weak password (passwordProblem()).
  User addUser(const NewUser& u, std::string_view password);
  std::optional<User> findUser(std::string_view name);
  std::optional<User> userById(long long id);
  // Every user, or a class's, ordered by name.
  std::vector<User> listUsers(std::string_view className = {});
  // Role, display name and class; AccountError when there is no such user.
  User updateUser(std::string_view name, std::optional<Role> role, std::optional<std::string> displayName,
                  std::optional<std::string> className);
  void setPassword(std::string_view name, std::string_view password);
  // Removes the user with their sessions and tokens; false when there was none.
  bool removeUser(std::string_view name);
  // The user when the password is theirs. Unknown names take as long as known ones.
  std::optional<User> checkPassword(std::string_view name, std::string_view password);

  long long countUsers();
  long long countAdmins();

  // The first-start path (labd --init-admin, labctl users init): when there is
  // no admin yet, creates `name` as admin with `password`, or with a generated
  // one when `password` is empty. `created` false: an admin existed already.
  struct FirstAdmin {
    bool created = false;
    bool generated = false;
    std::string password;  // the generated one, to print once
  };
  FirstAdmin ensureAdmin(const std::string& name, const std::string& password);

  std::vector<ClassInfo> listClasses();
  std::optional<ClassInfo> findClass(std::string_view name);
  // Creates the class when missing (title updated when given); returns it.
  ClassInfo ensureClass(std::string_view name, std::string_view title = {});

  // Why a user or class name is not acceptable ("" when it is).
  static std::string nameProblem(std::string_view name, std::string_view what);

 private:
  Database& db_;
};

}  // namespace rl::db
