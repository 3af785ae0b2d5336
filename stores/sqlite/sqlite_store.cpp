#include "sqlite/sqlite_store.h"

#include <sqlite3.h>

#include <chrono>
#include <climits>
#include <string>
#include <system_error>
#include <variant>

#include <nlohmann/json.hpp>

#include "common/data_dir.h"
#include "errors/errors.h"
#include "queue/content_hash.h"
#include "sqlite/sqlite_db.h"

namespace stipple::queue {
namespace {

namespace fs = std::filesystem;
using sqlite::exec;
using sqlite::Stmt;
using sqlite::WriteTxn;

// Schema versions in order (PRAGMA user_version = how many are applied). Version 1 is the
// schema of the first release, written IF NOT EXISTS so databases from before versioning
// (user_version 0, tables present) pass through it unchanged.
const Migrations kMigrations = {
    "CREATE TABLE IF NOT EXISTS jobs(\n  seq INTEGER PRIMARY KEY AUTOINCREMENT," +
        jobs_v1_columns({.i64 = "INTEGER", .i32 = "INTEGER", .f64 = "REAL"}) + R"sql();
CREATE INDEX IF NOT EXISTS jobs_by_status ON jobs(status, seq);
CREATE INDEX IF NOT EXISTS jobs_by_content ON jobs(content_key);
CREATE TABLE IF NOT EXISTS idempotency(
  key TEXT PRIMARY KEY,
  job_id TEXT NOT NULL);
)sql",
    // 2: attempts charged to the job apart from interruptions; the health probe's row.
    R"sql(
ALTER TABLE jobs ADD COLUMN failures INTEGER NOT NULL DEFAULT 0;
CREATE TABLE write_probe(k INTEGER PRIMARY KEY, at_ms INTEGER NOT NULL);
)sql",
};

JobRecord read_job(const Stmt& s) { return job_from_row(s); }

std::optional<JobRecord> select_job(sqlite3* db, const std::string& id) {
  Stmt s(db, std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = ?");
  s.bind(id);
  if (!s.step()) return std::nullopt;
  return read_job(s);
}

void remove_quietly(const fs::path& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
}

}  // namespace

SqliteStore::SqliteStore(const fs::path& data_dir, SqliteStoreParams params)
    : FileLayoutStore(data_dir), dir_(data_dir), params_(std::move(params)) {
  layout_.create();
  fs::path db_path = dir_ / "stipple.db";
  if (sqlite3_open_v2(db_path.c_str(), &db_,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                      nullptr) != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw Internal(db_path.string() + ": cannot open database: " + msg);
  }
  try {
    sqlite3_busy_timeout(db_, params_.busy_timeout_ms);
    exec(db_, "PRAGMA journal_mode=WAL");
    exec(db_, "PRAGMA foreign_keys=ON");
    sqlite::migrate(db_, kMigrations);
    readers_ = std::make_unique<sqlite::ReaderPool>(db_path.string(), 4, params_.busy_timeout_ms);
  } catch (...) {
    // A refused database (newer schema, unreadable) must not keep its handle and files open.
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

SqliteStore::~SqliteStore() { sqlite3_close(db_); }

SubmitResult SqliteStore::submit(const NewJob& nj) {
  std::lock_guard lock(mu_);
  check_input_format(nj.input_format);
  WriteTxn t(db_, true);
  auto existing = [&](const std::string& id) -> std::optional<SubmitResult> {
    auto job = select_job(db_, id);
    if (!job) return std::nullopt;
    if (!nj.idempotency_key.empty()) {
      Stmt s(db_, "INSERT OR IGNORE INTO idempotency(key, job_id) VALUES(?, ?)");
      s.bind(nj.idempotency_key).bind(id).step();
    }
    t.commit();
    remove_quietly(nj.staged_input);
    return SubmitResult{*job, false};
  };
  auto first_text = [&](const char* sql, const std::string& key) {
    Stmt s(db_, sql);
    s.bind(key);
    return s.step() ? s.text(0) : std::string();
  };
  if (!nj.idempotency_key.empty()) {
    std::string id = first_text("SELECT job_id FROM idempotency WHERE key = ?", nj.idempotency_key);
    if (!id.empty()) {
      if (auto r = existing(id)) return *r;
    }
  }
  if (!nj.content_key.empty()) {
    std::string id = first_text(
        "SELECT id FROM jobs WHERE content_key = ? AND status IN "
        "('queued', 'running', 'succeeded') ORDER BY seq DESC LIMIT 1",
        nj.content_key);
    if (!id.empty()) {
      if (auto r = existing(id)) return *r;
    }
  }
  JobRecord job = new_job_record(nj, now());
  layout_.place_upload(job, nj.staged_input);
  try {
    Stmt s(db_,
           "INSERT INTO jobs(id, status, input_format, options_json, content_key, stage, "
           "created_ms, version) VALUES(?, 'queued', ?, ?, ?, 'queued', ?, 1)");
    s.bind(job.id).bind(job.input_format).bind(job.options_json).bind(job.content_key);
    s.bind(job.created_ms).step();
    if (!nj.idempotency_key.empty()) {
      Stmt k(db_, "INSERT OR REPLACE INTO idempotency(key, job_id) VALUES(?, ?)");
      k.bind(nj.idempotency_key).bind(job.id).step();
    }
    t.commit();
  } catch (...) {
    remove_quietly(layout_.job_dir(job.id));
    throw;
  }
  hub_.changed(job.id, true);
  return SubmitResult{job, true};
}

std::optional<JobRecord> SqliteStore::get(const std::string& id) {
  return readers_->with_reader([&](sqlite3* db) { return select_job(db, id); });
}

std::vector<JobRecord> SqliteStore::list(int limit, const std::string& after_id) {
  std::vector<JobRecord> out;
  if (limit <= 0) return out;
  std::string sql = std::string("SELECT ") + kJobColumns + " FROM jobs ";
  if (!after_id.empty()) sql += "WHERE seq < (SELECT seq FROM jobs WHERE id = ?) ";
  sql += "ORDER BY seq DESC LIMIT ?";
  readers_->with_reader([&](sqlite3* db) {
    Stmt s(db, sql);
    if (!after_id.empty()) s.bind(after_id);
    s.bind(limit);
    while (s.step()) out.push_back(read_job(s));
  });
  return out;
}

std::vector<std::pair<std::string, int>> SqliteStore::requeue_expired_locked() {
  return end_running_locked("lease_expires_ms < ?", now());
}

std::vector<std::pair<std::string, int>> SqliteStore::end_running_locked(const char* where,
                                                                         const Arg& arg) {
  const int64_t t = now();
  std::vector<std::pair<std::string, int>> ended;
  {
    Stmt s(db_, std::string("SELECT id, attempts FROM jobs WHERE status = 'running' AND ") + where);
    std::visit([&](const auto& v) { s.bind(v); }, arg);
    while (s.step()) ended.emplace_back(s.text(0), int(s.i64(1)));
  }
  for (const auto& e : ended) end_attempt_locked(e.first, AttemptEnd::Interrupted, "", t);
  return ended;
}

void SqliteStore::end_attempt_locked(const std::string& id, AttemptEnd end,
                                     const std::string& problem_json, int64_t now_ms) {
  int attempts = 0, failures = 0;
  {
    Stmt s(db_, "SELECT attempts, failures FROM jobs WHERE id = ?");
    s.bind(id);
    if (!s.step()) return;
    attempts = int(s.i64(0));
    failures = int(s.i64(1));
  }
  AttemptVerdict v = judge_attempt_end(params_.retry, attempts, failures, end, problem_json);
  if (v.requeue) {
    // The last problem stays visible while the job waits for its next attempt.
    Stmt u(db_,
           "UPDATE jobs SET status = 'queued', worker_id = '', stage = 'queued', fraction = 0, "
           "failures = ?, error_json = CASE WHEN ? = '' THEN error_json ELSE ? END, "
           "version = version + 1 WHERE id = ?");
    u.bind(v.failures).bind(v.problem_json).bind(v.problem_json).bind(id).step();
    hub_.changed(id, true);
  } else {
    Stmt u(db_,
           "UPDATE jobs SET status = 'failed', finished_ms = ?, error_json = ?, worker_id = '', "
           "stage = 'failed', failures = ?, version = version + 1 WHERE id = ?");
    u.bind(now_ms).bind(v.problem_json).bind(v.failures).bind(id).step();
    hub_.changed(id, false);
  }
}

int SqliteStore::requeue_expired() {
  std::lock_guard lock(mu_);
  std::vector<std::pair<std::string, int>> expired;
  {
    WriteTxn t(db_, true);
    expired = requeue_expired_locked();
    t.commit();
  }
  for (const auto& [id, attempt] : expired) remove_attempt_dirs(layout_.job_dir(id), attempt);
  return int(expired.size());
}

std::optional<JobRecord> SqliteStore::claim(const std::string& worker_id, int64_t lease_ms) {
  std::lock_guard lock(mu_);
  WriteTxn t(db_, true);
  requeue_expired_locked();
  std::string id;
  {
    Stmt s(db_, "SELECT id FROM jobs WHERE status = 'queued' ORDER BY seq LIMIT 1");
    if (!s.step()) {
      t.commit();  // keep the requeues
      return std::nullopt;
    }
    id = s.text(0);
  }
  int64_t t0 = now();
  Stmt u(db_,
         "UPDATE jobs SET status = 'running', attempts = attempts + 1, worker_id = ?, "
         "lease_expires_ms = ?, started_ms = ?, stage = 'claimed', fraction = 0, "
         "version = version + 1 WHERE id = ?");
  u.bind(worker_id).bind(t0 + lease_ms).bind(t0).bind(id).step();
  auto job = select_job(db_, id);
  t.commit();
  hub_.changed(id, false);
  return job;
}

bool SqliteStore::heartbeat(const std::string& id, int attempt, int64_t lease_ms,
                            const std::string& stage, double fraction) {
  std::lock_guard lock(mu_);
  WriteTxn t(db_, false);
  Stmt u(db_,
         "UPDATE jobs SET lease_expires_ms = ?, stage = ?, fraction = ?, version = version + 1 "
         "WHERE id = ? AND attempts = ? AND status = 'running'");
  u.bind(now() + lease_ms).bind(stage).bind(fraction).bind(id).bind(attempt).step();
  bool ok = sqlite::changes(db_) == 1;
  t.commit();
  if (ok) hub_.changed(id, false);
  return ok;
}

bool SqliteStore::complete(const std::string& id, int attempt, const std::string& result_json) {
  std::lock_guard lock(mu_);
  WriteTxn t(db_, true);
  if (!holds_locked(id, attempt)) return false;
  // Publish under the write lock: no other attempt can pass the fence meanwhile.
  layout_.publish(id, attempt);
  Stmt u(db_,
         "UPDATE jobs SET status = 'succeeded', finished_ms = ?, result_json = ?, stage = 'done', "
         "fraction = 1, worker_id = '', version = version + 1 WHERE id = ?");
  u.bind(now()).bind(result_json).bind(id).step();
  t.commit();
  hub_.changed(id, false);
  // Output of attempts that lost their lease is of no use any more.
  remove_attempt_dirs(layout_.job_dir(id), INT_MAX);
  return true;
}

bool SqliteStore::fail(const std::string& id, int attempt, const std::string& problem_json,
                       AttemptEnd end) {
  std::lock_guard lock(mu_);
  {
    WriteTxn t(db_, true);
    if (!holds_locked(id, attempt)) return false;
    end_attempt_locked(id, end, problem_json, now());
    t.commit();
  }
  remove_attempt_dirs(layout_.job_dir(id), attempt);
  return true;
}

bool SqliteStore::release(const std::string& id, int attempt) {
  return fail(id, attempt, "", AttemptEnd::Interrupted);
}

bool SqliteStore::holds_locked(const std::string& id, int attempt) {
  Stmt s(db_, "SELECT 1 FROM jobs WHERE id = ? AND attempts = ? AND status = 'running'");
  s.bind(id).bind(attempt);
  return s.step();
}

int SqliteStore::release_worker(const std::string& worker_id) {
  if (worker_id.empty()) return 0;
  std::lock_guard lock(mu_);
  std::vector<std::pair<std::string, int>> jobs;
  {
    WriteTxn t(db_, true);
    jobs = end_running_locked("worker_id = ?", worker_id);
    t.commit();
  }
  for (const auto& [id, attempt] : jobs) remove_attempt_dirs(layout_.job_dir(id), attempt);
  return int(jobs.size());
}

void SqliteStore::check_writable() {
  {
    std::lock_guard lock(mu_);
    WriteTxn t(db_, true);
    Stmt u(db_, "INSERT OR REPLACE INTO write_probe(k, at_ms) VALUES(1, ?)");
    u.bind(now()).step();
    t.commit();
  }
  probe_writable_dir(tmp_dir());
}

RemoveOutcome SqliteStore::cancel_or_delete(const std::string& id) {
  if (!is_valid_id(id)) return RemoveOutcome::NotFound;
  std::lock_guard lock(mu_);
  WriteTxn t(db_, true);
  auto job = select_job(db_, id);
  if (!job) return RemoveOutcome::NotFound;
  if (!is_terminal(job->status)) {
    Stmt u(db_,
           "UPDATE jobs SET status = 'canceled', finished_ms = ?, worker_id = '', "
           "stage = 'canceled', version = version + 1 WHERE id = ?");
    u.bind(now()).bind(id).step();
    t.commit();
    hub_.changed(id, false);
    return RemoveOutcome::Canceled;
  }
  Stmt d(db_, "DELETE FROM jobs WHERE id = ?");
  d.bind(id).step();
  Stmt k(db_, "DELETE FROM idempotency WHERE job_id = ?");
  k.bind(id).step();
  t.commit();
  remove_quietly(layout_.job_dir(id));
  hub_.changed(id, false);
  return RemoveOutcome::Deleted;
}

QueueCounts SqliteStore::counts() {
  QueueCounts c;
  readers_->with_reader([&](sqlite3* db) {
    {
      Stmt s(db, "SELECT status, COUNT(*) FROM jobs GROUP BY status");
      while (s.step()) c.by_status[int(job_status_from_string(s.text(0)))] = s.i64(1);
    }
    Stmt s(db,
           "SELECT COALESCE(SUM(finished_ms - started_ms), 0), COUNT(*) FROM jobs "
           "WHERE status = 'succeeded'");
    if (s.step()) {
      c.succeeded_seconds_sum = double(s.i64(0)) / 1000.0;
      c.succeeded_count = s.i64(1);
    }
  });
  return c;
}

}  // namespace stipple::queue
