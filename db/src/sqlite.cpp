#include "robustlab/db/sqlite.hpp"

namespace rl::db {

Stmt::Stmt(sqlite3* db, const char* sql) : db_(db) {
  if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK) fail("prepare");
}
Stmt::~Stmt() { sqlite3_finalize(s_); }

Stmt& Stmt::bind(int i, long long v) {
  check(sqlite3_bind_int64(s_, i, v));
  return *this;
}
Stmt& Stmt::bind(int i, double v) {
  check(sqlite3_bind_double(s_, i, v));
  return *this;
}
Stmt& Stmt::bind(int i, const std::string& v) {
  check(sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  return *this;
}
Stmt& Stmt::bindNull(int i) {
  check(sqlite3_bind_null(s_, i));
  return *this;
}
Stmt& Stmt::bindBlob(int i, const void* p, std::size_t n) {
  check(sqlite3_bind_blob64(s_, i, p, n, SQLITE_STATIC));
  return *this;
}

bool Stmt::step() {
  const int rc = sqlite3_step(s_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail("step");
}
void Stmt::run() {
  while (step()) {
  }
  reset();
}
void Stmt::reset() {
  sqlite3_reset(s_);
  sqlite3_clear_bindings(s_);
}

long long Stmt::i64(int c) { return sqlite3_column_int64(s_, c); }
double Stmt::f64(int c) { return sqlite3_column_double(s_, c); }
bool Stmt::isNull(int c) { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
std::string Stmt::text(int c) {
  const auto* p = sqlite3_column_text(s_, c);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(s_, c)))
           : std::string();
}
const void* Stmt::blob(int c, std::size_t* n) {
  const void* p = sqlite3_column_blob(s_, c);
  *n = static_cast<std::size_t>(sqlite3_column_bytes(s_, c));
  return p;
}

void Stmt::check(int rc) {
  if (rc != SQLITE_OK) fail("bind");
}
void Stmt::fail(const char* what) { throw DbError(std::string("sqlite ") + what + ": " + sqlite3_errmsg(db_)); }

void exec(sqlite3* db, const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw DbError(std::string("sqlite: ") + msg + " in: " + sql);
  }
}

Transaction::Transaction(sqlite3* db) : db_(db) { exec(db_, "BEGIN IMMEDIATE"); }
Transaction::~Transaction() {
  if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
}
void Transaction::commit() {
  exec(db_, "COMMIT");
  done_ = true;
}

}  // namespace rl::db
