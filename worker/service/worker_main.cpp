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

#include "cli/flags.h"
#include "errors/errors.h"
#include "open_store.h"
#include "service/worker_service.h"

namespace {

std::atomic<bool> g_stop{false};

void on_signal(int) { g_stop.store(true); }

// The flag table: one line per flag; defaults are those of WorkerParams.
void add_flags(CLI::App& app, stipple::worker::WorkerParams& p, std::string& store_url,
               int64_t& lease_seconds) {
  using stipple::flags::add_int;
  app.add_option("--data", p.data_dir, "the data directory (job files; SQLite)")->required();
  app.add_option("--store", store_url, "sqlite (default, in --data) or postgresql://...");
  app.add_option("--id", p.id, "worker id in the job rows (default: host-pid)");
  add_int(app, "--lease-seconds", lease_seconds, 1, 3600, "a claimed job's lease");
  add_int(app, "--heartbeat-ms", p.heartbeat_ms, 10, 3600000, "lease renewal (0: lease / 3)");
  add_int(app, "--poll-ms", p.poll_ms, 10, 60000, "how often an idle worker looks for work");
  add_int(app, "--memory-mb", p.limits.memory_mb, 64, int64_t(1) << 24, "per-job memory limit");
  add_int(app, "--cpu-seconds", p.limits.cpu_seconds, 1, int64_t(1) << 31, "per-job CPU limit");
  add_int(app, "--wall-seconds", p.limits.wall_seconds, 1, int64_t(1) << 31, "per-job wall limit");
  add_int(app, "--threads", p.threads, 0, 256, "engine threads per job (0: all cores)");
  app.add_flag("--exit-when-idle", p.exit_when_idle, "exit when the queue is empty");
  app.add_flag("--supervised")->description("marks processes started by stipple-server");
}

// A worker on another host may start before the database: it waits for it, however long, until
// it is told to stop (open_store_waiting then returns null).
stipple::queue::StoreWait store_wait() {
  stipple::queue::StoreWait w;
  w.give_up_ms = -1;
  w.program = "stipple-worker";
  w.pause = [](int64_t ms) {
    if (!g_stop.load()) ::poll(nullptr, 0, int(ms));  // a signal cuts it short
    return !g_stop.load();
  };
  return w;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace stipple;
  try {
    worker::WorkerParams p;
    std::string store_url;  // "" : SQLite in --data
    int64_t lease_seconds = p.lease_ms / 1000;
    CLI::App app{"stipple-worker: claims jobs from the queue and runs them", "stipple-worker"};
    flags::configure(app);
    add_flags(app, p, store_url, lease_seconds);
    if (!flags::parse(app, argc, argv)) return 0;
    p.lease_ms = 1000 * lease_seconds;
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

    std::unique_ptr<queue::JobStore> opened =
        queue::open_store_waiting(store_url, p.data_dir, store_wait());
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
