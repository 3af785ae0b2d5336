#pragma once
// A real PostgreSQL for the tests, started by the tests themselves: initdb in a temporary folder
// as an unprivileged user (the tests may run as root, which PostgreSQL refuses), a free loopback
// port, stopped at the end. The binaries are Debian's postgresql-15 (/usr/lib/postgresql/15/bin,
// or STIPPLE_PG_BIN); without them available() is false and the tests skip with a message.
//
// One server serves a whole ctest run: `pg_test_server start DIR` (a ctest fixture) writes its
// URL to DIR/url, `pg_test_server stop DIR` stops it; test processes find it through
// STIPPLE_TEST_PG_DIR. A test process run by hand starts its own server instead (shared_url()).
#include <sys/types.h>

#include <filesystem>
#include <string>

namespace stipple::test {

class PgTestServer {
 public:
  // Finds the binaries; starts nothing.
  PgTestServer();
  ~PgTestServer();  // stop()
  PgTestServer(const PgTestServer&) = delete;
  PgTestServer& operator=(const PgTestServer&) = delete;

  bool available() const { return !bin_.empty(); }
  // initdb in `dir` (created) and start on a free 127.0.0.1 port. Throws std::runtime_error
  // with the server's log when it does not come up within 30 s.
  void start(const std::filesystem::path& dir);
  void stop();  // fast shutdown, waits for it
  // stop(), then the same data folder on the same port again (a database restart as clients
  // see it). Throws std::runtime_error when it does not come back within 30 s.
  void restart();
  // "postgresql://stipple@127.0.0.1:PORT/postgres" (trust authentication on loopback).
  std::string url(const std::string& database = "postgres") const;
  int port() const { return port_; }
  // Forgets the server without stopping it (the ctest fixture stops it by pid later).
  void release() { pid_ = -1; }
  pid_t pid() const { return pid_; }

 private:
  std::filesystem::path bin_, dir_;
  int port_ = 0;
  pid_t pid_ = -1;
  // Starts postgres on port_; false when it exited (port taken) or did not accept in 30 s.
  bool launch();
};

// The URL of a server for this test process: the ctest fixture's (STIPPLE_TEST_PG_DIR/url), or
// one started on first use and stopped at exit. Empty when PostgreSQL is not installed; `why`
// then says so.
std::string shared_pg_url(std::string* why = nullptr);

// Creates a fresh database on the server of `server_url` and returns its URL.
std::string create_test_database(const std::string& server_url);

}  // namespace stipple::test
