#include "postgresql/pg_store.h"

#include <chrono>
#include <climits>
#include <system_error>

#include "errors/errors.h"
#include "postgresql/pg_conn.h"
#include "queue/content_hash.h"

namespace stipple::queue {
namespace {

namespace fs = std::filesystem;
using pg::Result;
using pg::Txn;

// Schema versions in order (schema_migrations records the applied ones).
const Migrations kMigrations = {
    "CREATE TABLE jobs(\n  seq BIGSERIAL PRIMARY KEY," +
        jobs_v1_columns({.i64 = "BIGINT", .i32 = "INT", .f64 = "DOUBLE PRECISION"}) + R"sql(,
  failures INT NOT NULL DEFAULT 0);
CREATE INDEX jobs_queued ON jobs(seq) WHERE status = 'queued';
CREATE INDEX jobs_running ON jobs(lease_expires_ms) WHERE status = 'running';
CREATE INDEX jobs_by_content ON jobs(content_key);
CREATE TABLE idempotency(key TEXT PRIMARY KEY, job_id TEXT NOT NULL);
CREATE INDEX idempotency_by_job ON idempotency(job_id);
CREATE TABLE write_probe(k INT PRIMARY KEY, at_ms BIGINT NOT NULL);
)sql",
    // 2: the files themselves (pg_files.h), so hosts share no disk.
    R"sql(
CREATE TABLE job_files(
  job_id TEXT NOT NULL,
  name TEXT NOT NULL,
  size BIGINT NOT NULL,
  chunks INT NOT NULL,
  PRIMARY KEY(job_id, name));
CREATE TABLE job_file_chunks(
  job_id TEXT NOT NULL,
  name TEXT NOT NULL,
  n INT NOT NULL,
  data BYTEA NOT NULL,
  PRIMARY KEY(job_id, name, n));
ALTER TABLE job_file_chunks ALTER COLUMN data SET STORAGE EXTERNAL;
)sql",
    // 3: change announcements from every writer, delivered at commit (JobStore::wait_*).
    R"sql(
CREATE FUNCTION stipple_job_notify() RETURNS trigger AS $$
BEGIN
  IF TG_OP = 'DELETE' THEN
    PERFORM pg_notify('stipple_job', OLD.id);
    RETURN OLD;
  END IF;
  PERFORM pg_notify('stipple_job', NEW.id);
  IF NEW.status = 'queued' THEN
    PERFORM pg_notify('stipple_queue', '');
  END IF;
  RETURN NEW;
END $$ LANGUAGE plpgsql;
CREATE TRIGGER jobs_notify AFTER INSERT OR UPDATE OR DELETE ON jobs
  FOR EACH ROW EXECUTE FUNCTION stipple_job_notify();
)sql",
    // 4: the workers heard from (claims, heartbeats) for /metrics.
    R"sql(
CREATE TABLE workers(id TEXT PRIMARY KEY, seen_ms BIGINT NOT NULL, job_id TEXT NOT NULL);
)sql",
};

// One row of a result, as job_from_row reads it.
struct Row {
  const Result& r;
  int row;
  std::string text(int col) const { return r.text(row, col); }
  int64_t i64(int col) const { return r.i64(row, col); }
  double f64(int col) const { return r.f64(row, col); }
};

JobRecord read_job(const Result& r, int row) { return job_from_row(Row{r, row}); }

std::optional<JobRecord> select_job(pg::Connection& db, const std::string& id) {
  Result r = db.exec(std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = $1", {id},
                     pg::Format::Text, "select_job");
  if (r.rows() == 0) return std::nullopt;
  return read_job(r, 0);
}

void remove_quietly(const fs::path& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
}

}  // namespace

PgStore::PgStore(const std::string& url, const fs::path& data_dir, PgStoreParams params)
    : FileLayoutStore(data_dir),
      params_(std::move(params)),
      cache_(layout_.jobs(), params_.cache_bytes) {
  layout_.create();
  db_ = std::make_unique<pg::Connection>(url);
  pg::migrate(*db_, kMigrations);
  bulk_ = std::make_unique<pg::Connection>(url);
  readers_ = std::make_unique<pg::ConnectionPool>(url, 4);
  url_ = url;
  // The data folder is only this host's cache: folders of jobs the database no longer knows
  // (deleted through another host) are dropped, not orphans to refuse.
  for (const std::string& id : find_orphan_jobs(*this, layout_.jobs())) {
    remove_quietly(layout_.job_dir(id));
  }
}

PgStore::~PgStore() = default;

std::optional<JobRecord> PgStore::existing_job(const NewJob& nj) {
  std::string id;
  if (!nj.idempotency_key.empty()) {
    Result r = db_->exec("SELECT job_id FROM idempotency WHERE key = $1", {nj.idempotency_key});
    if (r.rows() > 0) id = r.text(0, 0);
  }
  std::optional<JobRecord> job = id.empty() ? std::nullopt : select_job(*db_, id);
  if (!job && !nj.content_key.empty()) {
    Result r = db_->exec(std::string("SELECT ") + kJobColumns +
                             " FROM jobs WHERE content_key = $1 AND status IN "
                             "('queued', 'running', 'succeeded') ORDER BY seq DESC LIMIT 1",
                         {nj.content_key});
    if (r.rows() > 0) job = read_job(r, 0);
  }
  return job;
}

SubmitResult PgStore::submit(const NewJob& nj) {
  check_input_format(nj.input_format);
  // The common repeat (same mesh or key again) is answered before any upload.
  std::optional<JobRecord> existing;
  {
    std::lock_guard lock(mu_);
    existing = existing_job(nj);
  }
  JobRecord job = new_job_record(nj, now());
  bool uploaded = false;
  if (!existing) {
    // Streamed under the new id before the row exists: nobody sees it until the row commits.
    store_upload(job, nj.staged_input);
    uploaded = true;
  }
  auto forget_upload = [&] {
    if (!uploaded) return;
    std::lock_guard lock(bulk_mu_);
    pg::delete_files(*bulk_, job.id, "");
  };
  try {
    std::lock_guard lock(mu_);
    Txn t(*db_);
    // Submits of the same keys from any server are serialised, so one job results.
    db_->exec("SELECT pg_advisory_xact_lock(hashtext($1)), pg_advisory_xact_lock(hashtext($2))",
              {"c:" + nj.content_key, "i:" + nj.idempotency_key});
    existing = existing_job(nj);
    if (existing) {
      if (!nj.idempotency_key.empty()) {
        db_->exec("INSERT INTO idempotency(key, job_id) VALUES($1, $2) ON CONFLICT DO NOTHING",
                  {nj.idempotency_key, existing->id});
      }
    } else {
      if (!uploaded) throw Internal("job store: a job vanished during submit; try again");
      db_->exec(
          "INSERT INTO jobs(id, status, input_format, options_json, content_key, stage, "
          "created_ms, version) VALUES($1, 'queued', $2, $3, $4, 'queued', $5, 1)",
          {job.id, job.input_format, job.options_json, job.content_key, job.created_ms});
      if (!nj.idempotency_key.empty()) {
        db_->exec(
            "INSERT INTO idempotency(key, job_id) VALUES($1, $2) ON CONFLICT (key) DO "
            "UPDATE SET job_id = EXCLUDED.job_id",
            {nj.idempotency_key, job.id});
      }
    }
    t.commit();
  } catch (...) {
    try {
      forget_upload();
    } catch (const std::exception&) {
    }
    throw;
  }
  if (existing) {
    forget_upload();
    remove_quietly(nj.staged_input);
    return SubmitResult{*existing, false};
  }
  // The staged file becomes this host's cached copy (a local worker need not fetch it).
  try {
    std::error_code ec;
    uint64_t size = fs::file_size(nj.staged_input, ec);
    layout_.place_upload(job, nj.staged_input);
    cache_.added(size);
  } catch (const std::exception&) {
    remove_quietly(nj.staged_input);
  }
  return SubmitResult{job, true};
}

std::optional<JobRecord> PgStore::get(const std::string& id) {
  auto reader = readers_->take();
  return select_job(*reader, id);
}

std::vector<JobRecord> PgStore::list(int limit, const std::string& after_id) {
  std::vector<JobRecord> out;
  if (limit <= 0) return out;
  auto reader = readers_->take();
  std::string sql = std::string("SELECT ") + kJobColumns + " FROM jobs ";
  std::vector<pg::Param> args;
  if (!after_id.empty()) {
    sql += "WHERE seq < (SELECT seq FROM jobs WHERE id = $1) ORDER BY seq DESC LIMIT $2";
    args = {after_id, limit};
  } else {
    sql += "ORDER BY seq DESC LIMIT $1";
    args = {limit};
  }
  Result r = reader->exec(sql, args);
  for (int i = 0; i < r.rows(); ++i) out.push_back(read_job(r, i));
  return out;
}

void PgStore::end_attempt_locked(const std::string& id, int attempts, int failures, AttemptEnd end,
                                 const std::string& problem_json) {
  AttemptVerdict v = judge_attempt_end(params_.retry, attempts, failures, end, problem_json);
  if (v.requeue) {
    // The last problem stays visible while the job waits for its next attempt.
    db_->exec(
        "UPDATE jobs SET status = 'queued', worker_id = '', stage = 'queued', fraction = 0, "
        "failures = $1, error_json = CASE WHEN $2 = '' THEN error_json ELSE $2 END, "
        "version = version + 1 WHERE id = $3",
        {v.failures, v.problem_json, id});
  } else {
    db_->exec(
        "UPDATE jobs SET status = 'failed', finished_ms = $1, error_json = $2, "
        "worker_id = '', stage = 'failed', failures = $3, version = version + 1 "
        "WHERE id = $4",
        {now(), v.problem_json, v.failures, id});
  }
}

std::vector<std::pair<std::string, int>> PgStore::interrupt_running(const std::string& where,
                                                                    const std::string& arg) {
  std::vector<std::pair<std::string, int>> ended;
  {
    Txn t(*db_);
    // SKIP LOCKED: rows another server is ending right now are its to end.
    Result r = db_->exec("SELECT id, attempts, failures FROM jobs WHERE status = 'running' AND " +
                             where + " FOR UPDATE SKIP LOCKED",
                         {arg});
    for (int i = 0; i < r.rows(); ++i) {
      end_attempt_locked(r.text(i, 0), int(r.i64(i, 1)), int(r.i64(i, 2)), AttemptEnd::Interrupted,
                         "");
      ended.emplace_back(r.text(i, 0), int(r.i64(i, 1)));
    }
    t.commit();
  }
  for (const auto& [id, attempt] : ended) remove_attempt_dirs(layout_.job_dir(id), attempt);
  return ended;
}

int PgStore::requeue_expired() {
  std::lock_guard lock(mu_);
  return int(interrupt_running("lease_expires_ms < $1::BIGINT", std::to_string(now())).size());
}

int PgStore::release_worker(const std::string& worker_id) {
  if (worker_id.empty()) return 0;
  std::lock_guard lock(mu_);
  return int(interrupt_running("worker_id = $1", worker_id).size());
}

std::optional<JobRecord> PgStore::claim(const std::string& worker_id, int64_t lease_ms) {
  std::lock_guard lock(mu_);
  interrupt_running("lease_expires_ms < $1::BIGINT", std::to_string(now()));
  int64_t t0 = now();
  Result r = db_->exec(
      std::string("UPDATE jobs SET status = 'running', attempts = attempts + 1, worker_id = $1, "
                  "lease_expires_ms = $2, started_ms = $3, stage = 'claimed', fraction = 0, "
                  "version = version + 1 WHERE id = (SELECT id FROM jobs WHERE status = 'queued' "
                  "ORDER BY seq LIMIT 1 FOR UPDATE SKIP LOCKED) RETURNING ") +
          kJobColumns,
      {worker_id, t0 + lease_ms, t0});
  std::optional<JobRecord> job;
  if (r.rows() > 0) job = read_job(r, 0);
  try {  // for /metrics only: a failure here must not lose the claimed job
    db_->exec(
        "INSERT INTO workers(id, seen_ms, job_id) VALUES($1, $2, $3) ON CONFLICT (id) DO "
        "UPDATE SET seen_ms = EXCLUDED.seen_ms, job_id = EXCLUDED.job_id",
        {worker_id, t0, job ? job->id : std::string()});
  } catch (const Internal&) {
  }
  return job;
}

bool PgStore::heartbeat(const std::string& id, int attempt, int64_t lease_ms,
                        const std::string& stage, double fraction) {
  std::lock_guard lock(mu_);
  const int64_t t = now();
  // The job's lease and the worker's last-seen time in one statement.
  Result r = db_->exec(
      "WITH j AS (UPDATE jobs SET lease_expires_ms = $1, stage = $2, fraction = $3, "
      "version = version + 1 WHERE id = $4 AND attempts = $5 AND status = 'running' "
      "RETURNING worker_id) INSERT INTO workers(id, seen_ms, job_id) SELECT worker_id, $6::BIGINT, "
      "$4::TEXT "
      "FROM j ON CONFLICT (id) DO UPDATE SET seen_ms = EXCLUDED.seen_ms, job_id = EXCLUDED.job_id",
      {t + lease_ms, stage, fraction, id, attempt, t});
  return r.affected() == 1;
}

bool PgStore::complete(const std::string& id, int attempt, const std::string& result_json) {
  const fs::path staged = layout_.staging(id, attempt);
  uint64_t bytes = 0;
  {
    std::lock_guard lock(bulk_mu_);
    Txn t(*bulk_);
    Result r = bulk_->exec(
        "SELECT 1 FROM jobs WHERE id = $1 AND attempts = $2 AND status = 'running' FOR UPDATE",
        {id, attempt});
    if (r.rows() == 0) return false;
    // Stored under the row lock, in the transaction that marks the job succeeded: a fenced-out
    // attempt's files never become visible, and no other attempt passes the fence meanwhile.
    pg::delete_files(*bulk_, id, "result/");
    std::error_code ec;
    // Subfolders too (tiles/, a scene's objects/<k>/): named by their relative path.
    for (const auto& e : fs::recursive_directory_iterator(staged)) {
      std::string name = fs::relative(e.path(), staged).generic_string();
      if (!e.is_regular_file(ec) || name.ends_with(".tmp") ||
          e.path().filename().string().starts_with("."))
        continue;
      pg::store_file(*bulk_, id, "result/" + name, e.path());
      bytes += e.file_size(ec);
    }
    bulk_->exec(
        "UPDATE jobs SET status = 'succeeded', finished_ms = $1, result_json = $2, "
        "stage = 'done', fraction = 1, worker_id = '', version = version + 1 "
        "WHERE id = $3",
        {now(), result_json, id});
    t.commit();
  }
  // This host keeps its output as the cached copy of the result.
  try {
    layout_.publish(id, attempt);
    cache_.added(bytes);
  } catch (const std::exception&) {
  }
  remove_attempt_dirs(layout_.job_dir(id), INT_MAX);
  return true;
}

bool PgStore::fail(const std::string& id, int attempt, const std::string& problem_json,
                   AttemptEnd end) {
  std::lock_guard lock(mu_);
  {
    Txn t(*db_);
    Result r = db_->exec(
        "SELECT attempts, failures FROM jobs WHERE id = $1 AND attempts = $2 AND "
        "status = 'running' FOR UPDATE",
        {id, attempt});
    if (r.rows() == 0) return false;
    end_attempt_locked(id, int(r.i64(0, 0)), int(r.i64(0, 1)), end, problem_json);
    t.commit();
  }
  remove_attempt_dirs(layout_.job_dir(id), attempt);
  return true;
}

bool PgStore::release(const std::string& id, int attempt) {
  return fail(id, attempt, "", AttemptEnd::Interrupted);
}

RemoveOutcome PgStore::cancel_or_delete(const std::string& id) {
  if (!is_valid_id(id)) return RemoveOutcome::NotFound;
  std::lock_guard lock(mu_);
  Txn t(*db_);
  Result r = db_->exec("SELECT status FROM jobs WHERE id = $1 FOR UPDATE", {id});
  if (r.rows() == 0) return RemoveOutcome::NotFound;
  if (!is_terminal(job_status_from_string(r.text(0, 0)))) {
    db_->exec(
        "UPDATE jobs SET status = 'canceled', finished_ms = $1, worker_id = '', "
        "stage = 'canceled', version = version + 1 WHERE id = $2",
        {now(), id});
    t.commit();
    return RemoveOutcome::Canceled;
  }
  db_->exec("DELETE FROM jobs WHERE id = $1", {id});
  db_->exec("DELETE FROM idempotency WHERE job_id = $1", {id});
  pg::delete_files(*db_, id, "");
  t.commit();
  remove_quietly(layout_.job_dir(id));
  return RemoveOutcome::Deleted;
}

QueueCounts PgStore::counts() {
  auto reader = readers_->take();
  QueueCounts c;
  Result r = reader->exec("SELECT status, COUNT(*) FROM jobs GROUP BY status");
  for (int i = 0; i < r.rows(); ++i) {
    c.by_status[int(job_status_from_string(r.text(i, 0)))] = r.i64(i, 1);
  }
  Result s = reader->exec(
      "SELECT COALESCE(SUM(finished_ms - started_ms), 0), COUNT(*) FROM jobs "
      "WHERE status = 'succeeded'");
  c.succeeded_seconds_sum = double(s.i64(0, 0)) / 1000.0;
  c.succeeded_count = s.i64(0, 1);
  return c;
}

std::vector<WorkerSeen> PgStore::seen_workers(int64_t within_ms) {
  std::lock_guard lock(mu_);
  const int64_t t = now();
  Result r = db_->exec("SELECT id, job_id, seen_ms FROM workers WHERE seen_ms >= $1 ORDER BY id",
                       {t - within_ms});
  std::vector<WorkerSeen> out;
  out.reserve(size_t(r.rows()));
  for (int i = 0; i < r.rows(); ++i) {
    out.push_back({r.text(i, 0), r.text(i, 1), std::max<int64_t>(0, t - r.i64(i, 2))});
  }
  return out;
}

void PgStore::check_writable() {
  {
    std::lock_guard lock(mu_);
    db_->exec(
        "INSERT INTO write_probe(k, at_ms) VALUES(1, $1) ON CONFLICT (k) DO UPDATE SET "
        "at_ms = EXCLUDED.at_ms",
        {now()});
  }
  probe_writable_dir(tmp_dir());
}

}  // namespace stipple::queue
