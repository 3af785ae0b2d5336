#include "postgresql/pg_conn.h"

#include <libpq-fe.h>
#include <poll.h>

#include <cstdio>
#include <cstdlib>

#include "common/data_dir.h"
#include "errors/errors.h"

namespace stipple::queue::pg {
namespace {

// The advisory lock key of schema migrations ("stipple" in ASCII, truncated).
constexpr const char* kMigrationLock = "SELECT pg_advisory_lock(7587317403)";
constexpr const char* kMigrationUnlock = "SELECT pg_advisory_unlock(7587317403)";

std::string message_of(pg_conn* c) {
  std::string m = c ? PQerrorMessage(c) : "out of memory";
  while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
  for (char& ch : m) ch = ch == '\n' ? ' ' : ch;
  return m;
}

}  // namespace

void Result::Free::operator()(pg_result* r) const { PQclear(r); }
int Result::rows() const { return PQntuples(r_.get()); }
std::string Result::text(int row, int col) const {
  return std::string(PQgetvalue(r_.get(), row, col), size_t(PQgetlength(r_.get(), row, col)));
}
std::string_view Result::bytes(int row, int col) const {
  return {PQgetvalue(r_.get(), row, col), size_t(PQgetlength(r_.get(), row, col))};
}
int64_t Result::i64(int row, int col) const {
  return std::strtoll(PQgetvalue(r_.get(), row, col), nullptr, 10);
}
double Result::f64(int row, int col) const {
  return std::strtod(PQgetvalue(r_.get(), row, col), nullptr);
}
int64_t Result::affected() const { return std::strtoll(PQcmdTuples(r_.get()), nullptr, 10); }

Param::Param(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  text = buf;
}

Connection::Connection(const std::string& url) : url_(url) {
  c_ = PQconnectdb(url_.c_str());
  if (PQstatus(c_) != CONNECTION_OK) {
    std::string m = message_of(c_);
    PQfinish(c_);
    c_ = nullptr;
    throw Unavailable("job store: cannot connect to PostgreSQL: " + m);
  }
  // NOTICEs ("relation already exists, skipping") are not for our users' logs.
  PQsetNoticeProcessor(
      c_, [](void*, const char*) {}, nullptr);
}

Connection::~Connection() { PQfinish(c_); }

void Connection::reconnect() {
  PQreset(c_);
  prepared_.clear();  // a new session
  if (PQstatus(c_) != CONNECTION_OK) {
    throw Internal("job store: PostgreSQL connection lost: " + message_of(c_));
  }
  for (const std::string& ch : channels_) run("LISTEN " + ch, {}, Format::Text);
}

void Connection::listen(const std::vector<std::string>& channels) {
  for (const std::string& ch : channels) exec("LISTEN " + ch);
  channels_ = channels;
}

std::vector<std::string> Connection::wait_notifications(int timeout_ms, bool& lost) {
  lost = false;
  std::vector<std::string> out;
  auto drain = [&] {
    while (PGnotify* n = PQnotifies(c_)) {
      out.emplace_back(n->extra ? n->extra : "");
      PQfreemem(n);
    }
  };
  if (PQstatus(c_) != CONNECTION_OK) {
    lost = true;
    reconnect();  // throws while the server is away; the caller waits and tries again
  }
  drain();
  if (!out.empty()) return out;
  pollfd p{PQsocket(c_), POLLIN, 0};
  int n = ::poll(&p, 1, timeout_ms);
  if (n > 0 && PQconsumeInput(c_) == 0) {
    // The server went away (restart): reconnect now and say that changes may be lost.
    lost = true;
    reconnect();
    return out;
  }
  drain();
  return out;
}

Result Connection::run(const std::string& sql, const std::vector<Param>& params, Format format,
                       const char* prepare_as) {
  std::vector<const char*> values;
  std::vector<int> lengths, formats;
  for (const auto& p : params) {
    values.push_back(p.data ? p.data : p.text.c_str());
    lengths.push_back(p.data ? int(p.size) : 0);
    formats.push_back(p.data ? 1 : 0);
  }
  pg_result* raw = nullptr;  // a failed PQprepare's result, reported below
  if (prepare_as && !prepared_.contains(prepare_as)) {
    raw = PQprepare(c_, prepare_as, sql.c_str(), int(values.size()), nullptr);
    if (raw && PQresultStatus(raw) == PGRES_COMMAND_OK) {
      PQclear(raw);
      raw = nullptr;
      prepared_.insert(prepare_as);
    }
  }
  if (!raw && prepare_as) {
    raw = PQexecPrepared(c_, prepare_as, int(values.size()), values.data(), lengths.data(),
                         formats.data(), int(format));
  } else if (!raw && values.empty() && format == Format::Text) {
    raw = PQexec(c_, sql.c_str());  // the simple protocol: several statements (migrations)
  } else if (!raw) {
    raw = PQexecParams(c_, sql.c_str(), int(values.size()), nullptr, values.data(), lengths.data(),
                       formats.data(), int(format));
  }
  ExecStatusType st = raw ? PQresultStatus(raw) : PGRES_FATAL_ERROR;
  if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) {
    std::string m = raw && *PQresultErrorMessage(raw) ? PQresultErrorMessage(raw) : message_of(c_);
    PQclear(raw);
    while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
    throw Internal("job store: " + m);
  }
  return Result(raw);
}

Result Connection::exec(const std::string& sql, const std::vector<Param>& params, Format format,
                        const char* prepare_as) {
  if (depth_ == 0 && PQstatus(c_) != CONNECTION_OK) reconnect();
  try {
    return run(sql, params, format, prepare_as);
  } catch (const Internal&) {
    // A server restart shows as a bad connection on the next statement: retry once outside a
    // transaction; inside one the whole transaction is lost and the caller's exception says so.
    if (depth_ != 0 || PQstatus(c_) == CONNECTION_OK) throw;
  }
  reconnect();
  return run(sql, params, format, prepare_as);
}

Txn::Txn(Connection& c) : c_(c) {
  c_.exec("BEGIN");
  c_.depth_ = 1;
}

Txn::~Txn() {
  if (!done_) {
    c_.depth_ = 0;
    if (PQstatus(c_.c_) == CONNECTION_OK) PQclear(PQexec(c_.c_, "ROLLBACK"));
  }
}

void Txn::commit() {
  c_.exec("COMMIT");
  c_.depth_ = 0;
  done_ = true;
}

ConnectionPool::Lease ConnectionPool::take() {
  std::unique_lock lock(mu_);
  freed_.wait(lock, [&] { return !idle_.empty() || open_ < size_; });
  if (!idle_.empty()) {
    std::unique_ptr<Connection> c = std::move(idle_.back());
    idle_.pop_back();
    return Lease(*this, std::move(c));
  }
  ++open_;
  lock.unlock();
  try {
    return Lease(*this, std::make_unique<Connection>(url_));
  } catch (...) {
    std::lock_guard relock(mu_);
    --open_;
    freed_.notify_one();
    throw;
  }
}

void ConnectionPool::give_back(std::unique_ptr<Connection> c) {
  {
    std::lock_guard lock(mu_);
    idle_.push_back(std::move(c));
  }
  freed_.notify_one();
}

void migrate(Connection& c, const std::vector<std::string>& migrations) {
  c.exec(kMigrationLock);
  try {
    c.exec(
        "CREATE TABLE IF NOT EXISTS schema_migrations(version INT PRIMARY KEY, "
        "applied_ms BIGINT NOT NULL)");
    int64_t have = c.exec("SELECT COALESCE(MAX(version), 0) FROM schema_migrations").i64(0, 0);
    check_schema_version(have, migrations.size());
    for (size_t v = size_t(have); v < migrations.size(); ++v) {
      Txn t(c);
      c.exec(migrations[v]);
      c.exec(
          "INSERT INTO schema_migrations(version, applied_ms) VALUES($1, "
          "(EXTRACT(EPOCH FROM now()) * 1000)::BIGINT)",
          {int64_t(v + 1)});
      t.commit();
    }
  } catch (...) {
    c.exec(kMigrationUnlock);
    throw;
  }
  c.exec(kMigrationUnlock);
}

}  // namespace stipple::queue::pg
