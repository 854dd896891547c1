// Small RAII helpers over the SQLite C API for the stores of this library
// (runs, and each feature's own file in db/src/). Every failure throws DbError
// with SQLite's message.
#pragma once

#include "robustlab/db/error.hpp"

#include <sqlite3.h>

#include <cstddef>
#include <string>
#include <string_view>

namespace rl::db {

// A prepared statement, finalized on scope exit.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql);
  Stmt(sqlite3* db, const std::string& sql) : Stmt(db, sql.c_str()) {}
  ~Stmt();
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(int i, long long v);
  Stmt& bind(int i, int v) { return bind(i, static_cast<long long>(v)); }
  Stmt& bind(int i, double v);
  Stmt& bind(int i, const std::string& v);
  Stmt& bind(int i, const char* v) { return bind(i, std::string(v)); }
  Stmt& bindNull(int i);
  // The blob must stay valid until the statement has run.
  Stmt& bindBlob(int i, const void* p, std::size_t n);

  bool step();  // true while there is a row
  void run();   // steps to the end, then resets for the next bindings
  void reset();

  long long i64(int c);
  double f64(int c);
  bool isNull(int c);
  std::string text(int c);
  const void* blob(int c, std::size_t* n);

 private:
  void check(int rc);
  [[noreturn]] void fail(const char* what);
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

void exec(sqlite3* db, const char* sql);

// BEGIN IMMEDIATE … COMMIT; rolls back unless commit() was called.
class Transaction {
 public:
  explicit Transaction(sqlite3* db);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  sqlite3* db_;
  bool done_ = false;
};

}  // namespace rl::db
