#include "sqlite/sqlite_db.h"

#include <sqlite3.h>

#include <algorithm>
#include <utility>

#include "common/data_dir.h"
#include "errors/errors.h"

namespace stipple::queue::sqlite {

void fail_db(sqlite3* db, const std::string& what) {
  throw Internal("job store: " + what + ": " + sqlite3_errmsg(db));
}

void exec(sqlite3* db, const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw Internal(std::string("job store: ") + msg + " (in: " + sql + ")");
  }
}

Stmt::Stmt(sqlite3* db, const std::string& sql) : db_(db) {
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st_, nullptr) != SQLITE_OK) {
    fail_db(db, "prepare '" + sql + "'");
  }
}

Stmt::~Stmt() { sqlite3_finalize(st_); }

Stmt& Stmt::bind(const std::string& v) {
  sqlite3_bind_text(st_, ++n_, v.data(), int(v.size()), SQLITE_TRANSIENT);
  return *this;
}

Stmt& Stmt::bind(int64_t v) {
  sqlite3_bind_int64(st_, ++n_, v);
  return *this;
}

Stmt& Stmt::bind(double v) {
  sqlite3_bind_double(st_, ++n_, v);
  return *this;
}

bool Stmt::step() {
  int rc = sqlite3_step(st_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail_db(db_, "step");
}

int64_t Stmt::i64(int col) const { return sqlite3_column_int64(st_, col); }
double Stmt::f64(int col) const { return sqlite3_column_double(st_, col); }

std::string Stmt::text(int col) const {
  auto* p = reinterpret_cast<const char*>(sqlite3_column_text(st_, col));
  return p ? std::string(p, size_t(sqlite3_column_bytes(st_, col))) : std::string();
}

WriteTxn::WriteTxn(sqlite3* db, bool durable) : db_(db) {
  exec(db_, durable ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL");
  exec(db_, "BEGIN IMMEDIATE");
}

WriteTxn::~WriteTxn() {
  if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
}

void WriteTxn::commit() {
  exec(db_, "COMMIT");
  done_ = true;
}

void migrate(sqlite3* db, const std::vector<std::string>& migrations) {
  for (;;) {
    WriteTxn t(db, true);
    int64_t version = 0;
    {
      Stmt s(db, "PRAGMA user_version");
      if (s.step()) version = s.i64(0);
    }
    check_schema_version(version, migrations.size());
    if (version == int64_t(migrations.size())) return;  // rolled back: nothing to do
    exec(db, migrations[size_t(version)].c_str());
    exec(db, ("PRAGMA user_version = " + std::to_string(version + 1)).c_str());
    t.commit();
  }
}

int changes(sqlite3* db) { return sqlite3_changes(db); }

ReaderPool::ReaderPool(std::string path, int size, int busy_timeout_ms)
    : path_(std::move(path)), size_(std::max(1, size)), busy_timeout_ms_(busy_timeout_ms) {}

ReaderPool::~ReaderPool() {
  for (sqlite3* db : idle_) sqlite3_close(db);
}

sqlite3* ReaderPool::borrow() {
  std::unique_lock lock(mu_);
  freed_.wait(lock, [&] { return !idle_.empty() || opened_ < size_; });
  if (!idle_.empty()) {
    sqlite3* db = idle_.back();
    idle_.pop_back();
    return db;
  }
  ++opened_;
  lock.unlock();
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path_.c_str(), &db, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr) !=
      SQLITE_OK) {
    std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    lock.lock();
    --opened_;
    freed_.notify_one();
    throw Internal(path_ + ": cannot open database: " + msg);
  }
  sqlite3_busy_timeout(db, busy_timeout_ms_);
  return db;
}

void ReaderPool::give_back(sqlite3* db) {
  {
    std::lock_guard lock(mu_);
    idle_.push_back(db);
  }
  freed_.notify_one();
}

}  // namespace stipple::queue::sqlite
