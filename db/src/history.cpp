// Tags, notes and the metric-sorted run list (robustlab/db/history.hpp).
#include "robustlab/db/history.hpp"

#include "robustlab/db/sqlite.hpp"

#include <algorithm>
#include <charconv>
#include <sstream>
#include <stdexcept>
#include <variant>

namespace rl::db {

Annotations getAnnotations(Database& db, long long runId) {
  auto all = annotationsOf(db, {runId});
  return all[runId];
}

std::map<long long, Annotations> annotationsOf(Database& db, const std::vector<long long>& runIds) {
  std::map<long long, Annotations> out;
  if (runIds.empty()) return out;
  db.read([&](sqlite3* c) {
    Stmt tags(c, "SELECT tag FROM run_tags WHERE run_id=? ORDER BY tag");
    Stmt notes(c, "SELECT notes, updated_at FROM run_notes WHERE run_id=?");
    for (long long id : runIds) {
      Annotations& a = out[id];
      tags.bind(1, id);
      while (tags.step()) a.tags.push_back(tags.text(0));
      tags.reset();
      notes.bind(1, id);
      if (notes.step()) {
        a.notes = notes.text(0);
        a.updatedAt = notes.text(1);
      }
      notes.reset();
    }
  });
  return out;
}

Annotations setAnnotations(Database& db, long long runId, std::vector<std::string> tags, const std::string& notes) {
  std::sort(tags.begin(), tags.end());
  tags.erase(std::unique(tags.begin(), tags.end()), tags.end());
  const std::string now = isoNow();
  db.write([&](sqlite3* c) {
    Transaction tx(c);
    Stmt del(c, "DELETE FROM run_tags WHERE run_id=?");
    del.bind(1, runId).run();
    Stmt ins(c, "INSERT INTO run_tags (run_id, tag) VALUES (?,?)");
    for (const auto& t : tags) ins.bind(1, runId).bind(2, t).run();
    Stmt n(c, "INSERT INTO run_notes (run_id, notes, updated_at) VALUES (?1,?2,?3) "
              "ON CONFLICT(run_id) DO UPDATE SET notes=?2, updated_at=?3");
    n.bind(1, runId).bind(2, notes).bind(3, now).run();
    tx.commit();
  });
  return getAnnotations(db, runId);
}

namespace {

// Binds positional parameters in the order the SQL text was built.
struct Sql {
  std::string text;
  std::vector<std::variant<long long, double, std::string>> args;
  void bindAll(Stmt& s) const {
    int i = 1;
    for (const auto& a : args) {
      if (const auto* p = std::get_if<long long>(&a)) s.bind(i, *p);
      else if (const auto* d = std::get_if<double>(&a)) s.bind(i, *d);
      else s.bind(i, std::get<std::string>(a));
      ++i;
    }
  }
};

std::string likeEscaped(const std::string& w) {
  std::string out = "%";
  for (char ch : w) {
    if (ch == '%' || ch == '_' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "%";
}

}  // namespace

std::vector<long long> historyIds(Database& db, const HistoryQuery& q, long long* total) {
  Sql where;
  where.text = " FROM runs r WHERE 1=1";
  auto eq = [&](const char* col, const std::string& v) {
    if (v.empty()) return;
    where.text += std::string(" AND r.") + col + " = ?";
    where.args.emplace_back(v);
  };
  eq("scenario", q.scenario);
  eq("controller", q.controller);
  eq("status", q.status);
  if (!q.tag.empty()) {
    where.text += " AND EXISTS (SELECT 1 FROM run_tags t WHERE t.run_id = r.id AND t.tag = ?)";
    where.args.emplace_back(q.tag);
  }
  for (const auto& g : q.gains) {
    static const std::vector<std::string> ops = {"=", "<", ">", "<=", ">="};
    if (std::find(ops.begin(), ops.end(), g.op) == ops.end()) throw std::invalid_argument("unknown comparison " + g.op);
    // "=" compares with a relative tolerance: gains typed as 0.1 are stored as doubles
    const std::string cmp = g.op == "=" ? "abs(j.value - ?) <= 1e-9 * max(1.0, abs(j.value))" : "j.value " + g.op + " ?";
    where.text += " AND EXISTS (SELECT 1 FROM params p, json_each(p.value) j WHERE p.run_id = r.id AND p.name = ? AND " + cmp + ")";
    where.args.emplace_back(g.name);
    where.args.emplace_back(g.value);
  }
  for (const auto& w : q.words) {
    where.text += " AND (r.scenario LIKE ? ESCAPE '\\' OR r.controller LIKE ? ESCAPE '\\'"
                  " OR EXISTS (SELECT 1 FROM run_tags t WHERE t.run_id = r.id AND t.tag LIKE ? ESCAPE '\\')"
                  " OR EXISTS (SELECT 1 FROM run_notes n WHERE n.run_id = r.id AND n.notes LIKE ? ESCAPE '\\'))";
    for (int k = 0; k < 4; ++k) where.args.emplace_back(likeEscaped(w));
  }
  Sql order;
  const std::string dir = q.ascending ? " ASC" : " DESC";
  if (q.sort == "id" || q.sort == "created_at" || q.sort.empty()) order.text = " ORDER BY r.id" + dir;
  else if (q.sort == "duration") order.text = " ORDER BY r.duration" + dir + ", r.id DESC";
  else {
    // a metric: the joint's |value|, or the largest over the joints; runs without it last
    std::string key = "(SELECT max(abs(m.value)) FROM metrics m WHERE m.run_id = r.id AND m.metric = ?";
    order.args.emplace_back(q.sort);
    if (q.joint >= 0) {
      key += " AND m.joint = ?";
      order.args.emplace_back(static_cast<long long>(q.joint));
    }
    key += ")";
    order.text = " ORDER BY " + key + " IS NULL, " + key + dir + ", r.id DESC";
    // the key appears twice: its arguments too
    auto again = order.args;
    order.args.insert(order.args.end(), again.begin(), again.end());
  }
  std::vector<long long> ids;
  db.read([&](sqlite3* c) {
    {
      Stmt s(c, "SELECT count(*)" + where.text);
      where.bindAll(s);
      *total = s.step() ? s.i64(0) : 0;
    }
    Sql all = where;
    all.text = "SELECT r.id" + where.text + order.text + " LIMIT ? OFFSET ?";
    all.args.insert(all.args.end(), order.args.begin(), order.args.end());
    all.args.emplace_back(static_cast<long long>(q.limit));
    all.args.emplace_back(static_cast<long long>(q.offset));
    Stmt s(c, all.text);
    all.bindAll(s);
    while (s.step()) ids.push_back(s.i64(0));
  });
  return ids;
}

void parseSearch(const std::string& text, HistoryQuery& q) {
  std::istringstream in(text);
  std::string tok;
  while (in >> tok) {
    const auto p = tok.find_first_of("=<>");
    if (p == std::string::npos || p == 0) {
      q.words.push_back(tok);
      continue;
    }
    std::size_t e = p + 1;
    if (e < tok.size() && tok[e] == '=' && tok[p] != '=') ++e;
    GainFilter g{tok.substr(0, p), tok.substr(p, e - p), 0};
    const std::string num = tok.substr(e);
    const char* b = num.data();
    const auto [ptr, ec] = std::from_chars(b, b + num.size(), g.value);
    if (num.empty() || ec != std::errc() || ptr != b + num.size())
      throw std::invalid_argument("'" + tok + "' is not a gain condition; write name=value, name<value or name>value (for example k>2)");
    q.gains.push_back(std::move(g));
  }
}

}  // namespace rl::db
