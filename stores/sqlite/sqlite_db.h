#pragma once
// Thin RAII helpers over the SQLite C API for the SQLite job store: statements with positional
// binding, write transactions, versioned migrations. Every failure throws Internal naming the
// statement and SQLite's message.
#include <cstdint>
#include <string>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace stipple::queue::sqlite {

[[noreturn]] void fail_db(sqlite3* db, const std::string& what);
void exec(sqlite3* db, const char* sql);

// A prepared statement with positional binding; finalized on scope exit.
class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& sql);
  ~Stmt();
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(const std::string& v);
  Stmt& bind(const char* v) { return bind(std::string(v)); }
  Stmt& bind(int64_t v);
  Stmt& bind(int v) { return bind(int64_t(v)); }
  Stmt& bind(double v);
  // True while there is a row.
  bool step();
  int64_t i64(int col) const;
  double f64(int col) const;
  std::string text(int col) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* st_ = nullptr;
  int n_ = 0;
};

// BEGIN IMMEDIATE takes the write lock up front, so two claimers never both read the same
// queued row; rolled back unless commit() is called. durable: synchronous=FULL (a state change
// survives power loss once acknowledged), else NORMAL (progress may be lost).
class WriteTxn {
 public:
  WriteTxn(sqlite3* db, bool durable);
  ~WriteTxn();
  WriteTxn(const WriteTxn&) = delete;
  WriteTxn& operator=(const WriteTxn&) = delete;
  void commit();

 private:
  sqlite3* db_;
  bool done_ = false;
};

// Applies migrations[v..] to a database at PRAGMA user_version v, each in its own write
// transaction that also sets user_version to its index + 1. Throws Internal when the database is
// newer than this program (user_version > migrations.size()).
void migrate(sqlite3* db, const std::vector<std::string>& migrations);

// Rows changed by the last statement of this connection.
int changes(sqlite3* db);

}  // namespace stipple::queue::sqlite
