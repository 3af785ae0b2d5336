// stipple-worker: claims jobs from the queue (SQLite in --data DIR, or --store postgresql://...)
// and runs them, files in --data DIR. Started by
// stipple-server (--workers N) or on its own against the same directory.
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "errors/errors.h"
#include "open_store.h"
#include "service/worker_service.h"

namespace {

std::atomic<bool> g_stop{false};

void on_signal(int) { g_stop.store(true); }

const char* kUsage =
    "usage: stipple-worker --data DIR [--store sqlite|postgresql://...] [--id ID]\n"
    "                      [--lease-seconds S] [--heartbeat-ms MS]\n"
    "                      [--poll-ms MS] [--memory-mb M] [--cpu-seconds S] [--wall-seconds S]\n"
    "                      [--threads T] [--exit-when-idle] [--supervised]\n";

int64_t parse_int(const std::string& flag, const std::string& v, int64_t lo, int64_t hi) {
  size_t used = 0;
  long long n = 0;
  try {
    n = std::stoll(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (v.empty() || used != v.size() || n < lo || n > hi) {
    throw stipple::InvalidInput(flag + " must be an integer in [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "], got '" + v + "'");
  }
  return n;
}

// Opens the store; while a PostgreSQL server cannot be reached (not up yet, restarting), tries
// again every second until it can or the worker is told to stop (nullptr). A worker on another
// host may start before the database.
std::unique_ptr<stipple::queue::JobStore> open_store_waiting(const std::string& url,
                                                             const std::string& data_dir) {
  for (bool logged = false;; logged = true) {
    try {
      return stipple::queue::open_store(url, data_dir);
    } catch (const stipple::Internal& e) {
      if (!stipple::queue::is_postgresql_url(url) ||
          std::string(e.what()).find("cannot connect") == std::string::npos) {
        throw;
      }
      if (!logged) std::fprintf(stderr, "stipple-worker: %s; trying again\n", e.what());
    }
    if (g_stop.load()) return nullptr;
    ::poll(nullptr, 0, 1000);
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace stipple;
  try {
    worker::WorkerParams p;
    std::string store_url;  // "" : SQLite in --data
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      if (a == "--help" || a == "-h") {
        std::fputs(kUsage, stdout);
        return 0;
      }
      if (a == "--exit-when-idle") {
        p.exit_when_idle = true;
        continue;
      }
      if (a == "--supervised") continue;  // marks processes started by stipple-server
      if (i + 1 >= argc) throw InvalidInput("flag " + a + " needs a value\n" + kUsage);
      std::string v = argv[++i];
      if (a == "--data")
        p.data_dir = v;
      else if (a == "--store")
        store_url = v;
      else if (a == "--id")
        p.id = v;
      else if (a == "--lease-seconds")
        p.lease_ms = 1000 * parse_int(a, v, 1, 3600);
      else if (a == "--heartbeat-ms")
        p.heartbeat_ms = parse_int(a, v, 10, 3600000);
      else if (a == "--poll-ms")
        p.poll_ms = parse_int(a, v, 10, 60000);
      else if (a == "--memory-mb")
        p.limits.memory_mb = parse_int(a, v, 64, int64_t(1) << 24);
      else if (a == "--cpu-seconds")
        p.limits.cpu_seconds = parse_int(a, v, 1, int64_t(1) << 31);
      else if (a == "--wall-seconds")
        p.limits.wall_seconds = parse_int(a, v, 1, int64_t(1) << 31);
      else if (a == "--threads")
        p.threads = int(parse_int(a, v, 0, 256));
      else
        throw InvalidInput("unknown flag " + a + "\n" + kUsage);
    }
    if (p.data_dir.empty()) throw InvalidInput(std::string("--data DIR is required\n") + kUsage);
    if (p.id.empty()) {
      char host[256] = "host";
      gethostname(host, sizeof host - 1);
      p.id = std::string(host) + "-" + std::to_string(getpid());
    }
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;  // no SA_RESTART: a signal interrupts poll() so the loop sees the flag
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGINT, &sa, nullptr);
    signal(SIGPIPE, SIG_IGN);

    std::unique_ptr<queue::JobStore> opened = open_store_waiting(store_url, p.data_dir);
    if (!opened) return 0;  // stopped while waiting for the database
    queue::JobStore& store = *opened;
    std::fprintf(stderr, "stipple-worker %s: ready on %s\n", p.id.c_str(), p.data_dir.c_str());
    worker::run_worker(store, p, g_stop);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stipple-worker: %s\n", e.what());
    return exit_status(e);
  }
}
