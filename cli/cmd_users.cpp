// labctl users add|list|passwd|remove|import|init: the lab's accounts in the
// labd database (db/include/robustlab/db/accounts.hpp). Every change is a row
// of the audit log (user "labctl", from "cli").
//
//   labctl users add NAME --role ROLE [--class C] [--display-name D] [--password-stdin] [--db FILE]
//       without --password-stdin a password is generated and printed once
//   labctl users list [--class C] [--json] [--db FILE]
//   labctl users passwd NAME [--password-stdin] [--db FILE]
//   labctl users remove NAME [--db FILE]
//   labctl users import ROSTER.csv [--class C] [--role student] [--db FILE]
//       columns (header row, any order): name, display_name, class, role, password;
//       prints "name,password" for each user whose password it generated
//   labctl users init [--name admin] [--db FILE]
//       the first admin, when there is none: password from ROBUSTLAB_ADMIN_PASSWORD or generated
#include "command.hpp"

#include "robustlab/db/accounts.hpp"
#include "robustlab/db/audit.hpp"
#include "robustlab/db/credentials.hpp"

#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <set>

namespace rl::cli {

namespace {

using nlohmann::json;

constexpr const char* kDefaultDb = "data/robustlab.db";

struct UsersArgs {
  std::string db = kDefaultDb;
  std::string name, role, className, displayName, roster, adminName = "admin";
  bool passwordStdin = false, json = false;
  CLI::Option* classOpt = nullptr;
  CLI::Option* displayOpt = nullptr;
  CLI::Option* roleOpt = nullptr;
};

db::Role roleOf(const std::string& s) {
  auto r = db::parseRole(s);
  if (!r) throw BadInput("unknown role '" + s + "'; allowed: admin, instructor, student, observer");
  return *r;
}

std::string readPasswordLine() {
  std::string line;
  if (!std::getline(std::cin, line)) throw BadInput("--password-stdin: no password on standard input");
  while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) line.pop_back();
  return line;
}

void audit(db::Database& d, const std::string& action, const std::string& target, json detail = json::object()) {
  const char* who = std::getenv("USER");
  detail["os_user"] = who ? who : "";
  db::AuditLog(d).record({0, "", 0, "labctl", "", "cli", action, target, std::move(detail), true});
}

int translate(const db::AccountError& e) {
  std::cerr << "labctl: " << e.what() << "\n";
  return e.kind() == db::AccountError::Kind::not_found || e.kind() == db::AccountError::Kind::bad_input ||
                 e.kind() == db::AccountError::Kind::conflict
             ? kExitBadInput
             : kExitFailure;
}

// RFC 4180 fields of one line (quotes, doubled quotes); nullopt on an unterminated quote.
std::optional<std::vector<std::string>> csvFields(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  if (quoted) return std::nullopt;
  for (auto& f : out) {
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.pop_back();
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.erase(f.begin());
  }
  return out;
}

int importRoster(db::Database& d, const UsersArgs& a) {
  std::ifstream in(a.roster);
  if (!in) throw BadInput("cannot read roster '" + a.roster + "'");
  std::string line;
  int lineNo = 0;
  std::map<std::string, int> col;
  struct Row {
    db::NewUser user;
    std::string password;
    int line;
  };
  std::vector<Row> rows;
  const std::set<std::string> known = {"name", "display_name", "class", "role", "password"};
  while (std::getline(in, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (lineNo == 1 && line.size() >= 3 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);  // BOM
    if (line.find_first_not_of(" \t,") == std::string::npos) continue;
    auto fields = csvFields(line);
    if (!fields) throw BadInput(a.roster + ":" + std::to_string(lineNo) + ": unterminated quote");
    if (col.empty()) {
      for (std::size_t i = 0; i < fields->size(); ++i) {
        std::string h = (*fields)[i];
        for (auto& ch : h) ch = static_cast<char>(ch == ' ' ? '_' : std::tolower(static_cast<unsigned char>(ch)));
        if (!known.count(h))
          throw BadInput(a.roster + ":1: unknown column '" + (*fields)[i] +
                         "'; allowed: name, display_name, class, role, password");
        col[h] = static_cast<int>(i);
      }
      if (!col.count("name")) throw BadInput(a.roster + ":1: the header row needs a 'name' column");
      continue;
    }
    auto get = [&](const std::string& c) {
      auto it = col.find(c);
      return it == col.end() || it->second >= static_cast<int>(fields->size()) ? std::string()
                                                                                : (*fields)[static_cast<std::size_t>(it->second)];
    };
    Row r;
    r.line = lineNo;
    r.user.name = get("name");
    r.user.displayName = get("display_name");
    r.user.className = get("class").empty() ? a.className : get("class");
    const std::string role = get("role").empty() ? a.role : get("role");
    r.user.role = roleOf(role);
    r.password = get("password");
    if (auto p = db::Accounts::nameProblem(r.user.name, "user"); !p.empty())
      throw BadInput(a.roster + ":" + std::to_string(lineNo) + ": user name '" + r.user.name + "': " + p);
    if (!r.password.empty())
      if (auto p = db::passwordProblem(r.password); !p.empty())
        throw BadInput(a.roster + ":" + std::to_string(lineNo) + ": " + p);
    rows.push_back(std::move(r));
  }
  if (col.empty()) throw BadInput("roster '" + a.roster + "' is empty; expected a header row with a 'name' column");
  db::Accounts acc(d);
  int added = 0, skipped = 0;
  std::cout << "name,password\n";
  for (const auto& r : rows) {
    if (acc.findUser(r.user.name)) {
      std::cerr << "labctl: " << a.roster << ":" << r.line << ": user '" << r.user.name << "' exists; skipped\n";
      ++skipped;
      continue;
    }
    const bool generate = r.password.empty();
    const std::string pw = generate ? db::generatePassword() : r.password;
    const auto u = acc.addUser(r.user, pw);
    audit(d, "user_add", "user " + u.name,
          {{"role", db::roleName(u.role)}, {"class", u.className}, {"via", "import " + a.roster}});
    if (generate) std::cout << u.name << "," << pw << "\n";
    ++added;
  }
  std::cerr << "labctl: imported " << added << " user(s), skipped " << skipped << " existing\n";
  return kExitOk;
}

}  // namespace

void registerUsersCommands(CLI::App& app, Context&, Commands& commands) {
  auto a = std::make_shared<UsersArgs>();
  auto* users = app.add_subcommand("users", "accounts of the lab: add, list, passwd, remove, import, init");
  users->require_subcommand(1);
  auto dbOption = [a](CLI::App* c) {
    c->add_option("--db", a->db, "labd's database file")->capture_default_str();
  };

  auto* add = users->add_subcommand("add", "add a user (prints a generated password once unless --password-stdin)");
  add->add_option("name", a->name, "user name (letters, digits, . _ - @)")->required();
  add->add_option("--role", a->role, "admin, instructor, student or observer")->required();
  add->add_option("--class", a->className, "the user's class (created when new)");
  add->add_option("--display-name", a->displayName, "the name shown in the dashboard (default: the user name)");
  add->add_flag("--password-stdin", a->passwordStdin, "read the password from the first line of standard input");
  dbOption(add);
  commands.add(add, [a] {
    db::Database d(a->db);
    db::Accounts acc(d);
    const db::Role role = roleOf(a->role);
    const std::string pw = a->passwordStdin ? readPasswordLine() : db::generatePassword();
    try {
      const auto u = acc.addUser({a->name, a->displayName, role, a->className}, pw);
      audit(d, "user_add", "user " + u.name, {{"role", db::roleName(u.role)}, {"class", u.className}});
      if (a->passwordStdin) std::cout << "added " << db::roleName(u.role) << " '" << u.name << "'\n";
      else std::cout << "added " << db::roleName(u.role) << " '" << u.name << "' with password: " << pw << "\n";
    } catch (const db::AccountError& e) {
      return translate(e);
    }
    return kExitOk;
  });

  auto* list = users->add_subcommand("list", "list the users (name, role, class, display name)");
  list->add_option("--class", a->className, "only this class");
  list->add_flag("--json", a->json, "print JSON");
  dbOption(list);
  commands.add(list, [a] {
    db::Database d(a->db);
    const auto all = db::Accounts(d).listUsers(a->className);
    if (a->json) {
      json out = json::array();
      for (const auto& u : all)
        out.push_back({{"id", u.id}, {"name", u.name}, {"display_name", u.displayName}, {"role", db::roleName(u.role)},
                       {"class", u.className.empty() ? json() : json(u.className)}, {"created_at", u.createdAt}});
      std::cout << out.dump(2) << "\n";
      return kExitOk;
    }
    std::cout << std::left << std::setw(20) << "NAME" << std::setw(12) << "ROLE" << std::setw(14) << "CLASS"
              << "DISPLAY NAME\n";
    for (const auto& u : all)
      std::cout << std::setw(20) << u.name << std::setw(12) << db::roleName(u.role) << std::setw(14)
                << (u.className.empty() ? "-" : u.className) << u.displayName << "\n";
    return kExitOk;
  });

  auto* passwd = users->add_subcommand("passwd", "set a user's password (ends their sessions)");
  passwd->add_option("name", a->name, "user name")->required();
  passwd->add_flag("--password-stdin", a->passwordStdin, "read the password from standard input (else one is generated)");
  dbOption(passwd);
  commands.add(passwd, [a] {
    db::Database d(a->db);
    const std::string pw = a->passwordStdin ? readPasswordLine() : db::generatePassword();
    try {
      db::Accounts(d).setPassword(a->name, pw);
    } catch (const db::AccountError& e) {
      return translate(e);
    }
    audit(d, "user_passwd", "user " + a->name);
    if (a->passwordStdin) std::cout << "password of '" << a->name << "' changed\n";
    else std::cout << "new password of '" << a->name << "': " << pw << "\n";
    return kExitOk;
  });

  auto* remove = users->add_subcommand("remove", "remove a user (their runs stay, with their name)");
  remove->add_option("name", a->name, "user name")->required();
  dbOption(remove);
  commands.add(remove, [a] {
    db::Database d(a->db);
    try {
      if (!db::Accounts(d).removeUser(a->name)) {
        std::cerr << "labctl: there is no user '" << a->name << "'\n";
        return kExitBadInput;
      }
    } catch (const db::AccountError& e) {
      return translate(e);
    }
    audit(d, "user_remove", "user " + a->name);
    std::cout << "removed '" << a->name << "'\n";
    return kExitOk;
  });

  auto* import = users->add_subcommand("import", "add a class from a CSV roster; prints name,password for new users");
  import->add_option("roster", a->roster, "CSV file with a header row: name[,display_name][,class][,role][,password]")
      ->required();
  import->add_option("--class", a->className, "class for rows without one");
  a->roleOpt = import->add_option("--role", a->role, "role for rows without one (default: student)");
  dbOption(import);
  commands.add(import, [a] {
    if (a->role.empty()) a->role = "student";
    db::Database d(a->db);
    try {
      return importRoster(d, *a);
    } catch (const db::AccountError& e) {
      return translate(e);
    }
  });

  auto* init = users->add_subcommand(
      "init", "create the first admin if there is none (password: $ROBUSTLAB_ADMIN_PASSWORD, or generated and printed once)");
  init->add_option("--name", a->adminName, "the admin's user name")->capture_default_str();
  dbOption(init);
  commands.add(init, [a] {
    db::Database d(a->db);
    const char* env = std::getenv("ROBUSTLAB_ADMIN_PASSWORD");
    try {
      const auto r = db::Accounts(d).ensureAdmin(a->adminName, env ? env : "");
      if (!r.created) {
        std::cout << "an admin exists already; nothing to do\n";
        return kExitOk;
      }
      audit(d, "user_add", "user " + a->adminName, {{"role", "admin"}, {"via", "init"}});
      if (r.generated)
        std::cout << "created admin '" << a->adminName << "' with one-time password: " << r.password
                  << "\n(shown only now; change it with labctl users passwd " << a->adminName << ")\n";
      else
        std::cout << "created admin '" << a->adminName << "' with the password from ROBUSTLAB_ADMIN_PASSWORD\n";
    } catch (const db::AccountError& e) {
      return translate(e);
    }
    return kExitOk;
  });
}

}  // namespace rl::cli
