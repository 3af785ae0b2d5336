// pg_test_server start|stop DIR: the ctest fixture that runs one PostgreSQL for a whole test run
// (tests/support/pg_test_server.h). `start` initdb's DIR/pg, starts the server in the background
// and writes its URL to DIR/url (nothing, and exit 0, when PostgreSQL is not installed: the tests
// skip); `stop` stops it and removes DIR.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "pg_test_server.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: pg_test_server start|stop DIR\n");
    return 2;
  }
  std::string cmd = argv[1];
  fs::path dir = argv[2];
  if (cmd == "stop") {
    std::ifstream f(dir / "pid");
    pid_t pid = 0;
    if (f >> pid && pid > 0) {
      ::kill(pid, SIGINT);  // fast shutdown; the postmaster is not our child any more
      for (int i = 0; i < 300 && ::kill(pid, 0) == 0; ++i) ::usleep(20000);
    }
    std::error_code ec;
    fs::remove_all(dir, ec);
    return 0;
  }
  if (cmd != "start") return 2;
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  stipple::test::PgTestServer server;
  if (!server.available()) {
    std::printf("PostgreSQL 15 not installed: the PostgreSQL tests will skip\n");
    return 0;
  }
  try {
    server.start(dir / "pg");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pg_test_server: %s\n", e.what());
    return 1;
  }
  std::ofstream(dir / "pid") << server.pid() << "\n";
  std::ofstream(dir / "url.tmp") << server.url() << "\n";
  fs::rename(dir / "url.tmp", dir / "url");
  std::printf("PostgreSQL for the tests at %s\n", server.url().c_str());
  server.release();  // keeps running after we exit; `stop` ends it
  return 0;
}
