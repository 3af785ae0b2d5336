#pragma once
// Real processes for the integration tests: the built stipple-server (with its stipple-worker
// children) on a free port of 127.0.0.1 with a temporary --data directory, and a plain HTTP
// client. Readiness is polled with a bounded deadline, never slept for.
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "pg_test_server.h"

namespace stipple::test {

using Clock = std::chrono::steady_clock;

// Polls `ready` every few milliseconds until it holds or the deadline passes.
inline bool wait_until(const std::function<bool()>& ready, std::chrono::milliseconds deadline) {
  auto end = Clock::now() + deadline;
  while (Clock::now() < end) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return ready();
}

inline std::filesystem::path make_temp_dir(const std::string& tag) {
  std::string templ = (std::filesystem::temp_directory_path() / ("stipple_" + tag + "_XXXXXX"));
  if (!mkdtemp(templ.data())) throw std::runtime_error("mkdtemp failed");
  return templ;
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Starts a program with stdout and stderr appended to `log`; returns its pid.
inline pid_t spawn_logged(const std::vector<std::string>& args, const std::filesystem::path& log) {
  pid_t pid = fork();
  if (pid == 0) {
    FILE* f = std::fopen(log.c_str(), "a");
    if (f) {
      dup2(fileno(f), 1);
      dup2(fileno(f), 2);
    }
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// Runs a program to completion, output to `log`. Returns its exit status (-1 when signaled).
inline int run_program(const std::vector<std::string>& args, const std::filesystem::path& log) {
  pid_t pid = spawn_logged(args, log);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The store the integration tests run against: SQLite in the data folder, or with
// STIPPLE_TEST_STORE=postgresql a fresh database on the tests' PostgreSQL (pg_test_server.h).
// Returns the flags to pass to stipple-server and stipple-worker ({} for SQLite); the same
// database for the same data folder, as servers restarted on one folder share its store.
inline std::vector<std::string> test_store_for(const std::filesystem::path& data_dir) {
  const char* kind = std::getenv("STIPPLE_TEST_STORE");
  if (!kind || std::string(kind) != "postgresql") return {};
  static std::map<std::string, std::vector<std::string>> by_folder;
  auto& flags = by_folder[std::filesystem::absolute(data_dir).lexically_normal().string()];
  if (flags.empty()) {
    std::string why, server = shared_pg_url(&why);
    if (server.empty()) throw std::runtime_error("STIPPLE_TEST_STORE=postgresql: " + why);
    flags = {"--store", create_test_database(server)};
  }
  return flags;
}

inline bool testing_postgresql() {
  const char* kind = std::getenv("STIPPLE_TEST_STORE");
  return kind && std::string(kind) == "postgresql";
}

class ServerProcess {
 public:
  // Extra flags after the defaults (--port 0, --data, --workers 2, --lease-seconds 5...).
  ServerProcess(std::filesystem::path data_dir, std::vector<std::string> extra = {})
      : data_(std::move(data_dir)), extra_(std::move(extra)), store_(test_store_for(data_)) {
    signal(SIGPIPE, SIG_IGN);  // a server closing early must fail a request, not the test
    start();
  }
  ~ServerProcess() { stop(); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  void start() {
    std::filesystem::create_directories(data_);
    port_file_ = data_ / "port";
    std::filesystem::remove(port_file_);
    std::vector<std::string> args = {STIPPLE_SERVER_BIN,
                                     "--host",
                                     "127.0.0.1",
                                     "--port",
                                     "0",
                                     "--port-file",
                                     port_file_.string(),
                                     "--data",
                                     data_.string(),
                                     "--worker-bin",
                                     STIPPLE_WORKER_BIN,
                                     "--web",
                                     (data_ / "no-web").string()};
    bool has_workers = false, has_lease = false;
    for (const auto& e : extra_) {
      has_workers = has_workers || e == "--workers";
      has_lease = has_lease || e == "--lease-seconds";
    }
    if (!has_workers) args.insert(args.end(), {"--workers", "2"});
    if (!has_lease) args.insert(args.end(), {"--lease-seconds", "5"});
    args.insert(args.end(), store_.begin(), store_.end());
    args.insert(args.end(), extra_.begin(), extra_.end());
    log_ = data_.parent_path() / (data_.filename().string() + "-server.log");
    pid_ = spawn_logged(args, log_);
    bool up = wait_until(
        [&] {
          std::ifstream f(port_file_);
          if (!(f >> port_)) return false;
          auto r = client().Get("/healthz");
          return r && r->status == 200;
        },
        std::chrono::seconds(15));
    if (!up) throw std::runtime_error("stipple-server did not come up; log: " + read_file(log_));
  }

  // SIGTERM and wait (the server stops its workers, which give their jobs back).
  void stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  // SIGKILL: the server gets no chance to clean up (its workers get SIGTERM by PDEATHSIG).
  void kill_hard() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }

  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_connection_timeout(5, 0);
    c.set_read_timeout(30, 0);
    c.set_write_timeout(30, 0);
    return c;
  }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  const std::filesystem::path& log() const { return log_; }
  // --store flags of this server's store (empty for SQLite), for workers started beside it.
  const std::vector<std::string>& store_args() const { return store_; }

 private:
  std::filesystem::path data_, port_file_, log_;
  std::vector<std::string> extra_;
  std::vector<std::string> store_;
  pid_t pid_ = -1;
  int port_ = 0;
};

inline nlohmann::json parse_json(const httplib::Result& r) {
  if (!r) return nlohmann::json();
  return nlohmann::json::parse(r->body, nullptr, false);
}

// Polls the job until it is succeeded, failed or canceled; returns its last JSON.
inline nlohmann::json wait_for_job(const ServerProcess& s, const std::string& id,
                                   std::chrono::seconds deadline = std::chrono::seconds(120)) {
  nlohmann::json job;
  auto cli = s.client();
  wait_until(
      [&] {
        auto r = cli.Get(("/v1/jobs/" + id).c_str());
        if (!r || r->status != 200) return false;
        job = nlohmann::json::parse(r->body, nullptr, false);
        std::string st = job.value("status", "");
        return st == "succeeded" || st == "failed" || st == "canceled";
      },
      deadline);
  return job;
}

inline httplib::Result upload(httplib::Client& cli, const std::string& mesh,
                              const std::string& filename, const std::string& options_json,
                              const httplib::Headers& headers = {}) {
  httplib::MultipartFormDataItems items = {{"mesh", mesh, filename, "application/octet-stream"}};
  if (!options_json.empty()) items.push_back({"options", options_json, "", ""});
  return cli.Post("/v1/jobs", headers, items);
}

}  // namespace stipple::test
