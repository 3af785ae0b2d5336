#include "pg_test_server.h"

#include <libpq-fe.h>
#include <netinet/in.h>
#include <pwd.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

namespace stipple::test {
namespace {

namespace fs = std::filesystem;

int free_port() {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(fd);
    throw std::runtime_error("pg_test_server: no free loopback port");
  }
  ::close(fd);
  return ntohs(a.sin_port);
}

// The user the server runs as: ourselves, or `nobody` when we are root.
const passwd* server_user() { return ::geteuid() == 0 ? ::getpwnam("nobody") : nullptr; }

// fork + (drop to the server user) + exec, output appended to `log`.
pid_t spawn_as_server_user(const std::vector<std::string>& args, const fs::path& log) {
  const passwd* pw = server_user();
  pid_t pid = ::fork();
  if (pid == 0) {
    if (FILE* f = std::fopen(log.c_str(), "a")) {
      ::dup2(fileno(f), 1);
      ::dup2(fileno(f), 2);
    }
    if (pw && (::setgid(pw->pw_gid) != 0 || ::setuid(pw->pw_uid) != 0)) _exit(126);
    ::setenv("LC_ALL", "C.UTF-8", 1);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

bool accepts(const std::string& url) {
  PGconn* c = PQconnectdb(url.c_str());
  bool ok = PQstatus(c) == CONNECTION_OK;
  PQfinish(c);
  return ok;
}

}  // namespace

PgTestServer::PgTestServer() {
  std::vector<fs::path> candidates;
  if (const char* b = std::getenv("STIPPLE_PG_BIN")) candidates.emplace_back(b);
  candidates.emplace_back("/usr/lib/postgresql/15/bin");
  for (const auto& c : candidates) {
    std::error_code ec;
    if (fs::exists(c / "initdb", ec) && fs::exists(c / "postgres", ec)) {
      bin_ = c;
      break;
    }
  }
}

PgTestServer::~PgTestServer() { stop(); }

void PgTestServer::start(const fs::path& dir) {
  if (!available()) throw std::runtime_error("PostgreSQL binaries not found");
  dir_ = dir;
  fs::create_directories(dir_ / "db");
  fs::create_directories(dir_ / "sock");
  if (const passwd* pw = server_user()) {
    for (const auto& p : {dir_, dir_ / "db", dir_ / "sock"}) {
      if (::chown(p.c_str(), pw->pw_uid, pw->pw_gid) != 0) {
        throw std::runtime_error("cannot hand " + p.string() + " to user nobody");
      }
    }
  }
  fs::path log = dir_ / "postgres.log";
  pid_t init = spawn_as_server_user({(bin_ / "initdb").string(), "-D", (dir_ / "db").string(), "-U",
                                     "stipple", "--auth=trust", "--no-sync", "-E", "UTF8"},
                                    log);
  int status = 0;
  ::waitpid(init, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error("initdb failed: " + slurp(log));
  }
  for (int tries = 0; tries < 5; ++tries) {
    port_ = free_port();
    if (launch()) return;
    stop();
  }
  throw std::runtime_error("PostgreSQL did not come up: " + slurp(log));
}

bool PgTestServer::launch() {
  fs::path log = dir_ / "postgres.log";
  // fsync off: test data need not survive a power cut, and it keeps CREATE DATABASE fast.
  pid_ = spawn_as_server_user(
      {(bin_ / "postgres").string(), "-D", (dir_ / "db").string(), "-p", std::to_string(port_),
       "-c", "listen_addresses=127.0.0.1", "-c",
       "unix_socket_directories=" + (dir_ / "sock").string(), "-c", "fsync=off", "-c",
       "synchronous_commit=off", "-c", "full_page_writes=off", "-c", "max_connections=200"},
      log);
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    if (accepts(url())) return true;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {  // port taken meanwhile
      pid_ = -1;
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

void PgTestServer::restart() {
  stop();
  if (!launch()) {
    stop();
    throw std::runtime_error("PostgreSQL did not come back: " + slurp(dir_ / "postgres.log"));
  }
}

void PgTestServer::stop() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGINT);  // fast shutdown
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

std::string PgTestServer::url(const std::string& database) const {
  return "postgresql://stipple@127.0.0.1:" + std::to_string(port_) + "/" + database +
         "?connect_timeout=5";
}

std::string shared_pg_url(std::string* why) {
  const char* d = std::getenv("STIPPLE_TEST_PG_DIR");
#ifdef STIPPLE_PG_TEST_DIR
  if (!d) d = STIPPLE_PG_TEST_DIR;
#endif
  if (d) {
    std::string url;
    std::ifstream f(fs::path(d) / "url");
    if (std::getline(f, url) && !url.empty() && accepts(url)) return url;
  }
  static std::unique_ptr<PgTestServer> own;
  static std::string own_url, own_why;
  static fs::path own_dir;
  if (own_url.empty() && own_why.empty()) {
    own = std::make_unique<PgTestServer>();
    if (!own->available()) {
      own_why = "PostgreSQL 15 binaries not found (install postgresql-15)";
    } else {
      own_dir = fs::temp_directory_path() / ("stipple_pg_" + std::to_string(::getpid()) + "_" +
                                             std::to_string(std::random_device{}()));
      own->start(own_dir);
      own_url = own->url();
      std::atexit([] {
        own->stop();
        std::error_code ec;
        fs::remove_all(own_dir, ec);
      });
    }
  }
  if (why) *why = own_why;
  return own_url;
}

std::string create_test_database(const std::string& server_url) {
  std::mt19937_64 rng(std::random_device{}());
  char name[32];
  std::snprintf(name, sizeof name, "t%llu",
                static_cast<unsigned long long>(rng() % 1000000000000ull));
  PGconn* c = PQconnectdb(server_url.c_str());
  if (PQstatus(c) != CONNECTION_OK) {
    std::string msg = PQerrorMessage(c);
    PQfinish(c);
    throw std::runtime_error("cannot connect to the test PostgreSQL: " + msg);
  }
  PGresult* r = PQexec(c, (std::string("CREATE DATABASE ") + name).c_str());
  bool ok = PQresultStatus(r) == PGRES_COMMAND_OK;
  std::string msg = PQerrorMessage(c);
  PQclear(r);
  PQfinish(c);
  if (!ok) throw std::runtime_error("CREATE DATABASE failed: " + msg);
  // postgresql://user@host:port/<database>?options: the database name replaced.
  size_t at = server_url.rfind('/') + 1, q = server_url.find('?', at);
  std::string out = server_url;
  out.replace(at, q == std::string::npos ? std::string::npos : q - at, name);
  return out;
}

}  // namespace stipple::test
