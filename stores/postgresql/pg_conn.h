#pragma once
// Thin RAII helpers over libpq for the PostgreSQL job store: one connection with reconnect,
// parameterised statements (text format), transactions, versioned migrations under an advisory
// lock. Every failure throws Internal with PostgreSQL's message (never the connection URL, which
// may hold a password).
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <vector>

struct pg_conn;
struct pg_result;

namespace stipple::queue::pg {

// A query result; rows and columns by index, values as text.
class Result {
 public:
  explicit Result(pg_result* r) : r_(r) {}
  int rows() const;
  std::string text(int row, int col) const;
  std::string_view bytes(int row, int col) const;  // the value as stored (valid with the Result)
  int64_t i64(int row, int col) const;
  double f64(int row, int col) const;
  int64_t affected() const;  // rows changed by an INSERT/UPDATE/DELETE

 private:
  struct Free {
    void operator()(pg_result* r) const;
  };
  std::unique_ptr<pg_result, Free> r_;
};

// A statement parameter: text, or an integer/real formatted as text, or raw bytes (bytea, sent
// in binary: no escaping, no copy beyond the caller's buffer).
struct Param {
  Param(std::string v) : text(std::move(v)) {}
  Param(const char* v) : text(v) {}
  Param(int64_t v) : text(std::to_string(v)) {}
  Param(int v) : text(std::to_string(v)) {}
  Param(double v);
  static Param bytes(const char* data, size_t size) {
    Param p("");
    p.data = data;
    p.size = size;
    return p;
  }
  std::string text;
  const char* data = nullptr;  // set: a binary parameter of `size` bytes
  size_t size = 0;
};

// How result values come back: text, or binary (a bytea column's raw bytes).
enum class Format { Text = 0, Binary = 1 };

class Connection {
 public:
  // Connects (libpq URL or keyword string). Throws Internal when the server cannot be reached.
  explicit Connection(const std::string& url);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Runs one statement. Outside a transaction a lost connection is re-established and the
  // statement retried once (every statement outside a transaction is safe to repeat or is a
  // fenced update whose second run changes nothing). With `prepare_as` (a name, one per distinct
  // `sql`), the statement is prepared once per connection and then only executed: parsed and
  // planned once, not per call (for the hot reads).
  Result exec(const std::string& sql, const std::vector<Param>& params = {},
              Format format = Format::Text, const char* prepare_as = nullptr);
  bool in_transaction() const { return depth_ > 0; }

  // LISTEN on `channels` (re-issued after a reconnect). wait_notifications() waits up to
  // `timeout_ms` for NOTIFYs and returns their payloads; `lost` is set when the connection broke
  // and was re-established, so notifications may have been missed (the caller looks itself).
  void listen(const std::vector<std::string>& channels);
  std::vector<std::string> wait_notifications(int timeout_ms, bool& lost);

 private:
  friend class Txn;
  Result run(const std::string& sql, const std::vector<Param>& params, Format format,
             const char* prepare_as = nullptr);
  std::vector<std::string> channels_;
  std::set<std::string> prepared_;  // names prepared in this session (a reconnect forgets them)
  void reconnect();
  std::string url_;
  pg_conn* c_ = nullptr;
  int depth_ = 0;
};

// BEGIN ... COMMIT; rolled back unless commit() is called. The first statement reconnects when
// the connection was lost since the last transaction.
class Txn {
 public:
  explicit Txn(Connection& c);
  ~Txn();
  Txn(const Txn&) = delete;
  Txn& operator=(const Txn&) = delete;
  void commit();

 private:
  Connection& c_;
  bool done_ = false;
};

// Up to `size` connections for statements that need no transaction of the caller's (reads): a
// thread takes one for a statement or two and gives it back; connections open on first need.
class ConnectionPool {
 public:
  ConnectionPool(std::string url, size_t size) : url_(std::move(url)), size_(size) {}
  class Lease {
   public:
    Lease(ConnectionPool& pool, std::unique_ptr<Connection> c) : pool_(pool), c_(std::move(c)) {}
    ~Lease() { pool_.give_back(std::move(c_)); }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    Connection& operator*() const { return *c_; }
    Connection* operator->() const { return c_.get(); }

   private:
    ConnectionPool& pool_;
    std::unique_ptr<Connection> c_;
  };
  // A free connection, waiting while all `size` are taken. Throws Internal when it cannot connect.
  Lease take();

 private:
  void give_back(std::unique_ptr<Connection> c);
  std::string url_;
  size_t size_;
  std::mutex mu_;
  std::condition_variable freed_;
  std::vector<std::unique_ptr<Connection>> idle_;
  size_t open_ = 0;
};

// Applies migrations[v..] (schema_migrations holds the applied versions 1..v), each in its own
// transaction, all under a session advisory lock so servers starting together apply each once.
// Throws Internal when the database is newer than this program.
void migrate(Connection& c, const std::vector<std::string>& migrations);

}  // namespace stipple::queue::pg
