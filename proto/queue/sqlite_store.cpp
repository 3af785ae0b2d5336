#include "queue/sqlite_store.h"

#include <sqlite3.h>

#include <chrono>
#include <string>
#include <system_error>

#include <nlohmann/json.hpp>

#include "errors/errors.h"
#include "format/mesh_formats.h"
#include "queue/content_hash.h"

namespace stipple::queue {
namespace {

namespace fs = std::filesystem;

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS jobs(
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  id TEXT NOT NULL UNIQUE,
  status TEXT NOT NULL,
  input_format TEXT NOT NULL,
  options_json TEXT NOT NULL,
  content_key TEXT NOT NULL,
  stage TEXT NOT NULL DEFAULT 'queued',
  fraction REAL NOT NULL DEFAULT 0,
  created_ms INTEGER NOT NULL,
  started_ms INTEGER NOT NULL DEFAULT 0,
  finished_ms INTEGER NOT NULL DEFAULT 0,
  attempts INTEGER NOT NULL DEFAULT 0,
  worker_id TEXT NOT NULL DEFAULT '',
  lease_expires_ms INTEGER NOT NULL DEFAULT 0,
  result_json TEXT NOT NULL DEFAULT '',
  error_json TEXT NOT NULL DEFAULT '',
  version INTEGER NOT NULL DEFAULT 0);
CREATE INDEX IF NOT EXISTS jobs_by_status ON jobs(status, seq);
CREATE INDEX IF NOT EXISTS jobs_by_content ON jobs(content_key);
CREATE TABLE IF NOT EXISTS idempotency(
  key TEXT PRIMARY KEY,
  job_id TEXT NOT NULL);
)sql";

constexpr const char* kColumns =
    "id, status, input_format, options_json, content_key, stage, fraction, created_ms, "
    "started_ms, finished_ms, attempts, worker_id, lease_expires_ms, result_json, error_json, "
    "version";

[[noreturn]] void fail_db(sqlite3* db, const std::string& what) {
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

// A prepared statement with positional binding; finalized on scope exit.
class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st_, nullptr) != SQLITE_OK) {
      fail_db(db, "prepare '" + sql + "'");
    }
  }
  ~Stmt() { sqlite3_finalize(st_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(const std::string& v) {
    sqlite3_bind_text(st_, ++n_, v.data(), int(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind(const char* v) { return bind(std::string(v)); }
  Stmt& bind(int64_t v) {
    sqlite3_bind_int64(st_, ++n_, v);
    return *this;
  }
  Stmt& bind(int v) { return bind(int64_t(v)); }
  Stmt& bind(double v) {
    sqlite3_bind_double(st_, ++n_, v);
    return *this;
  }
  // True while there is a row.
  bool step() {
    int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail_db(db_, "step");
  }
  int64_t i64(int col) const { return sqlite3_column_int64(st_, col); }
  double f64(int col) const { return sqlite3_column_double(st_, col); }
  std::string text(int col) const {
    auto* p = reinterpret_cast<const char*>(sqlite3_column_text(st_, col));
    return p ? std::string(p, size_t(sqlite3_column_bytes(st_, col))) : std::string();
  }

 private:
  sqlite3* db_;
  sqlite3_stmt* st_ = nullptr;
  int n_ = 0;
};

JobRecord read_job(const Stmt& s) {
  JobRecord j;
  j.id = s.text(0);
  j.status = job_status_from_string(s.text(1));
  j.input_format = s.text(2);
  j.options_json = s.text(3);
  j.content_key = s.text(4);
  j.stage = s.text(5);
  j.fraction = s.f64(6);
  j.created_ms = s.i64(7);
  j.started_ms = s.i64(8);
  j.finished_ms = s.i64(9);
  j.attempts = int(s.i64(10));
  j.worker_id = s.text(11);
  j.lease_expires_ms = s.i64(12);
  j.result_json = s.text(13);
  j.error_json = s.text(14);
  j.version = s.i64(15);
  return j;
}

std::optional<JobRecord> select_job(sqlite3* db, const std::string& id) {
  Stmt s(db, std::string("SELECT ") + kColumns + " FROM jobs WHERE id = ?");
  s.bind(id);
  if (!s.step()) return std::nullopt;
  return read_job(s);
}

// BEGIN IMMEDIATE takes the write lock up front, so two claimers never both read the same
// queued row; rolled back unless commit() is called.
class WriteTxn {
 public:
  explicit WriteTxn(sqlite3* db, bool durable) : db_(db) {
    // FULL: a state change survives power loss once acknowledged. Progress can be lost.
    exec(db_, durable ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL");
    exec(db_, "BEGIN IMMEDIATE");
  }
  ~WriteTxn() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() {
    exec(db_, "COMMIT");
    done_ = true;
  }

 private:
  sqlite3* db_;
  bool done_ = false;
};

std::string lost_problem(int attempts, int max_attempts, const std::string& why) {
  nlohmann::json p = {{"type", "/problems/attempts-exhausted"},
                      {"title", "The job failed after repeated worker losses"},
                      {"status", 500},
                      {"detail", "attempt " + std::to_string(attempts) + " of " +
                                     std::to_string(max_attempts) + " " + why + "; giving up"},
                      {"fault", "internal"}};
  return p.dump();
}

void remove_quietly(const fs::path& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
}

}  // namespace

SqliteStore::SqliteStore(const fs::path& data_dir, SqliteStoreParams params)
    : dir_(data_dir), params_(std::move(params)) {
  std::error_code ec;
  fs::create_directories(dir_ / "tmp", ec);
  if (!ec) fs::create_directories(dir_ / "jobs", ec);
  if (ec) throw Internal(dir_.string() + ": cannot create data directory: " + ec.message());
  fs::path db_path = dir_ / "stipple.db";
  if (sqlite3_open_v2(db_path.c_str(), &db_,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                      nullptr) != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw Internal(db_path.string() + ": cannot open database: " + msg);
  }
  sqlite3_busy_timeout(db_, params_.busy_timeout_ms);
  exec(db_, "PRAGMA journal_mode=WAL");
  exec(db_, "PRAGMA foreign_keys=ON");
  WriteTxn t(db_, true);
  exec(db_, kSchema);
  t.commit();
}

SqliteStore::~SqliteStore() { sqlite3_close(db_); }

int64_t SqliteStore::now() const {
  if (params_.now_ms) return params_.now_ms();
  using namespace std::chrono;
  return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

fs::path SqliteStore::tmp_dir() const { return dir_ / "tmp"; }

fs::path SqliteStore::input_path(const JobRecord& job) const {
  if (!is_valid_id(job.id)) throw Internal("job store: invalid job id");
  return dir_ / "jobs" / job.id / ("input." + job.input_format);
}

fs::path SqliteStore::result_dir(const std::string& id) const {
  if (!is_valid_id(id)) throw Internal("job store: invalid job id");
  return dir_ / "jobs" / id / "result";
}

fs::path SqliteStore::staging_dir(const std::string& id, int attempt) const {
  if (!is_valid_id(id)) throw Internal("job store: invalid job id");
  return dir_ / "jobs" / id / ("attempt-" + std::to_string(attempt));
}

SubmitResult SqliteStore::submit(const NewJob& nj) {
  std::lock_guard lock(mu_);
  if (!mesh_format_named(nj.input_format)) {
    throw Internal("job store: unexpected input format '" + nj.input_format + "'");
  }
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
  JobRecord job;
  job.id = random_id();
  job.status = JobStatus::Queued;
  job.input_format = nj.input_format;
  job.options_json = nj.options_json;
  job.content_key = nj.content_key;
  job.stage = "queued";
  job.created_ms = now();
  job.version = 1;
  fs::path input = input_path(job);
  std::error_code ec;
  fs::create_directories(input.parent_path(), ec);
  if (!ec) fs::rename(nj.staged_input, input, ec);
  if (ec) {
    remove_quietly(input.parent_path());
    throw Internal(input.string() + ": cannot move the upload into place: " + ec.message());
  }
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
    remove_quietly(input.parent_path());
    throw;
  }
  return SubmitResult{job, true};
}

std::optional<JobRecord> SqliteStore::get(const std::string& id) {
  std::lock_guard lock(mu_);
  return select_job(db_, id);
}

std::vector<JobRecord> SqliteStore::list(int limit, const std::string& after_id) {
  std::lock_guard lock(mu_);
  std::vector<JobRecord> out;
  if (limit <= 0) return out;
  std::string sql = std::string("SELECT ") + kColumns + " FROM jobs ";
  if (!after_id.empty()) sql += "WHERE seq < (SELECT seq FROM jobs WHERE id = ?) ";
  sql += "ORDER BY seq DESC LIMIT ?";
  Stmt s(db_, sql);
  if (!after_id.empty()) s.bind(after_id);
  s.bind(limit);
  while (s.step()) out.push_back(read_job(s));
  return out;
}

int SqliteStore::requeue_expired_locked() {
  int64_t t = now();
  int touched = 0;
  Stmt s(db_, "SELECT id, attempts FROM jobs WHERE status = 'running' AND lease_expires_ms < ?");
  s.bind(t);
  std::vector<std::pair<std::string, int>> expired;
  while (s.step()) expired.emplace_back(s.text(0), int(s.i64(1)));
  for (const auto& [id, attempts] : expired) {
    requeue_or_fail_locked(id, attempts, t, "lost its worker (lease expired)");
    ++touched;
  }
  return touched;
}

void SqliteStore::requeue_or_fail_locked(const std::string& id, int attempts, int64_t now_ms,
                                         const char* why) {
  if (attempts >= params_.max_attempts) {
    Stmt u(db_,
           "UPDATE jobs SET status = 'failed', finished_ms = ?, error_json = ?, worker_id = '', "
           "stage = 'failed', version = version + 1 WHERE id = ?");
    u.bind(now_ms).bind(lost_problem(attempts, params_.max_attempts, why));
    u.bind(id).step();
  } else {
    Stmt u(db_,
           "UPDATE jobs SET status = 'queued', worker_id = '', stage = 'queued', fraction = 0, "
           "version = version + 1 WHERE id = ?");
    u.bind(id).step();
  }
}

int SqliteStore::requeue_expired() {
  std::lock_guard lock(mu_);
  WriteTxn t(db_, true);
  int n = requeue_expired_locked();
  t.commit();
  return n;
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
  bool ok = sqlite3_changes(db_) == 1;
  t.commit();
  return ok;
}

bool SqliteStore::complete(const std::string& id, int attempt, const std::string& result_json) {
  std::lock_guard lock(mu_);
  WriteTxn t(db_, true);
  {
    Stmt s(db_, "SELECT 1 FROM jobs WHERE id = ? AND attempts = ? AND status = 'running'");
    s.bind(id).bind(attempt);
    if (!s.step()) return false;
  }
  // Publish under the write lock: no other attempt can pass the fence meanwhile.
  fs::path staged = staging_dir(id, attempt), result = result_dir(id);
  std::error_code ec;
  fs::remove_all(result, ec);
  fs::rename(staged, result, ec);
  if (ec) throw Internal(result.string() + ": cannot publish the result: " + ec.message());
  Stmt u(db_,
         "UPDATE jobs SET status = 'succeeded', finished_ms = ?, result_json = ?, stage = 'done', "
         "fraction = 1, worker_id = '', version = version + 1 WHERE id = ?");
  u.bind(now()).bind(result_json).bind(id).step();
  t.commit();
  // Output of attempts that lost their lease is of no use any more.
  for (const auto& e : fs::directory_iterator(dir_ / "jobs" / id, ec)) {
    if (e.path().filename().string().starts_with("attempt-")) remove_quietly(e.path());
  }
  return true;
}

bool SqliteStore::fail(const std::string& id, int attempt, const std::string& problem_json,
                       bool retry) {
  std::lock_guard lock(mu_);
  WriteTxn t(db_, true);
  int attempts = 0;
  {
    Stmt s(db_, "SELECT attempts FROM jobs WHERE id = ? AND attempts = ? AND status = 'running'");
    s.bind(id).bind(attempt);
    if (!s.step()) return false;
    attempts = int(s.i64(0));
  }
  if (retry && attempts < params_.max_attempts) {
    Stmt u(db_,
           "UPDATE jobs SET status = 'queued', worker_id = '', stage = 'queued', fraction = 0, "
           "error_json = ?, version = version + 1 WHERE id = ?");
    u.bind(problem_json).bind(id).step();
  } else {
    Stmt u(db_,
           "UPDATE jobs SET status = 'failed', finished_ms = ?, error_json = ?, worker_id = '', "
           "stage = 'failed', version = version + 1 WHERE id = ?");
    u.bind(now()).bind(problem_json).bind(id).step();
  }
  t.commit();
  remove_quietly(staging_dir(id, attempt));
  return true;
}

bool SqliteStore::release(const std::string& id, int attempt) {
  std::lock_guard lock(mu_);
  WriteTxn t(db_, true);
  Stmt s(db_, "SELECT attempts FROM jobs WHERE id = ? AND attempts = ? AND status = 'running'");
  s.bind(id).bind(attempt);
  if (!s.step()) return false;
  int attempts = int(s.i64(0));
  if (attempts >= params_.max_attempts) {
    Stmt u(db_,
           "UPDATE jobs SET status = 'failed', finished_ms = ?, error_json = ?, worker_id = '', "
           "stage = 'failed', version = version + 1 WHERE id = ?");
    u.bind(now()).bind(lost_problem(attempts, params_.max_attempts, "was interrupted")).bind(id);
    u.step();
  } else {
    Stmt u(db_,
           "UPDATE jobs SET status = 'queued', worker_id = '', stage = 'queued', fraction = 0, "
           "version = version + 1 WHERE id = ?");
    u.bind(id).step();
  }
  t.commit();
  remove_quietly(staging_dir(id, attempt));
  return true;
}

int SqliteStore::release_worker(const std::string& worker_id) {
  if (worker_id.empty()) return 0;
  std::lock_guard lock(mu_);
  WriteTxn t(db_, true);
  Stmt s(db_, "SELECT id, attempts FROM jobs WHERE status = 'running' AND worker_id = ?");
  s.bind(worker_id);
  std::vector<std::pair<std::string, int>> jobs;
  while (s.step()) jobs.emplace_back(s.text(0), int(s.i64(1)));
  const int64_t t_ms = now();
  for (const auto& [id, attempts] : jobs) {
    requeue_or_fail_locked(id, attempts, t_ms, "lost its worker (died)");
  }
  t.commit();
  for (const auto& [id, attempts] : jobs) remove_quietly(staging_dir(id, attempts));
  return int(jobs.size());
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
    return RemoveOutcome::Canceled;
  }
  Stmt d(db_, "DELETE FROM jobs WHERE id = ?");
  d.bind(id).step();
  Stmt k(db_, "DELETE FROM idempotency WHERE job_id = ?");
  k.bind(id).step();
  t.commit();
  remove_quietly(dir_ / "jobs" / id);
  return RemoveOutcome::Deleted;
}

QueueCounts SqliteStore::counts() {
  std::lock_guard lock(mu_);
  QueueCounts c;
  {
    Stmt s(db_, "SELECT status, COUNT(*) FROM jobs GROUP BY status");
    while (s.step()) c.by_status[int(job_status_from_string(s.text(0)))] = s.i64(1);
  }
  Stmt s(db_,
         "SELECT COALESCE(SUM(finished_ms - started_ms), 0), COUNT(*) FROM jobs "
         "WHERE status = 'succeeded'");
  if (s.step()) {
    c.succeeded_seconds_sum = double(s.i64(0)) / 1000.0;
    c.succeeded_count = s.i64(1);
  }
  return c;
}

std::string_view to_string(JobStatus s) {
  switch (s) {
    case JobStatus::Queued:
      return "queued";
    case JobStatus::Running:
      return "running";
    case JobStatus::Succeeded:
      return "succeeded";
    case JobStatus::Failed:
      return "failed";
    case JobStatus::Canceled:
      return "canceled";
  }
  return "unknown";
}

JobStatus job_status_from_string(std::string_view s) {
  if (s == "queued") return JobStatus::Queued;
  if (s == "running") return JobStatus::Running;
  if (s == "succeeded") return JobStatus::Succeeded;
  if (s == "failed") return JobStatus::Failed;
  if (s == "canceled") return JobStatus::Canceled;
  throw Internal("job store: unknown job status '" + std::string(s) + "'");
}

}  // namespace stipple::queue
