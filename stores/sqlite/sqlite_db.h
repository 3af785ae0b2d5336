#pragma once
// Thin RAII helpers over the SQLite C API for the SQLite job store: statements with positional
// binding, write transactions, versioned migrations. Every failure throws Internal naming the
// statement and SQLite's message.
#include <condition_variable>
#include <cstdint>
#include <mutex>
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

// Read-only connections to one database, for the reads of many threads at once: in WAL mode a
// reader neither waits for the store's write lock nor for a writer's fsync. At most `size` are
// opened (on demand); each serves one thread at a time.
class ReaderPool {
 public:
  ReaderPool(std::string path, int size, int busy_timeout_ms);
  ~ReaderPool();
  ReaderPool(const ReaderPool&) = delete;
  ReaderPool& operator=(const ReaderPool&) = delete;

  // Runs f(db) on a connection of the pool (waiting for one when all are busy).
  template <class F>
  auto with_reader(F&& f) {
    sqlite3* db = borrow();
    struct GiveBack {
      ReaderPool* pool;
      sqlite3* db;
      ~GiveBack() { pool->give_back(db); }
    } back{this, db};
    return f(db);
  }

 private:
  sqlite3* borrow();
  void give_back(sqlite3* db);

  std::string path_;
  int size_, busy_timeout_ms_;
  std::mutex mu_;
  std::condition_variable freed_;
  std::vector<sqlite3*> idle_;
  int opened_ = 0;
};

}  // namespace stipple::queue::sqlite
