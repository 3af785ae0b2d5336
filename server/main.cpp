// stipple-server: the HTTP API, the web client's files, and N supervised stipple-worker
// processes, all on one data directory (see proto/openapi.yaml and docs/).
#include <httplib.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <sys/resource.h>

#include "api.h"
#include "cli/flags.h"
#include "data_checks.h"
#include "errors/errors.h"
#include "format/file_io.h"
#include "http/connection_server.h"
#include "import_build.h"
#include "open_store.h"
#include "problem.h"
#include "refine_blocks.h"
#include "supervisor.h"
#include "view_renderer.h"

namespace {

namespace fs = std::filesystem;
using namespace stipple;

struct Flags {
  std::string host = "127.0.0.1";  // never the network unless asked (--host 0.0.0.0)
  int port = 8080;
  fs::path data = "stipple-data";
  int workers = -1;  // -1: number of cores
  fs::path web;
  uint64_t max_upload = 512ull << 20;
  std::string token;
  int lease_seconds = 30;
  fs::path worker_bin;
  int64_t memory_mb = 8192;
  int64_t cpu_seconds = 7200;
  int64_t wall_seconds = 3600;
  int worker_threads = 0;  // 0: cores / workers
  fs::path port_file;
  int events_poll_ms = 200;
  fs::path render_bin;
  int render_concurrency = 2;
  int64_t refine_cache_bytes = int64_t(512) << 20;  // cached refinement blocks, all jobs (LRU)
  int max_connections = 4096;
  int head_timeout_ms = 10000;      // first byte to end of a request head; 408 after
  int idle_timeout_ms = 5000;       // a kept-alive connection waiting for its next request
  bool quarantine_orphans = false;  // move job folders the store does not know aside
  std::string store;                // --store: "" (SQLite in --data) or a postgresql:// URL
  bool migrate_only = false;        // apply the store's schema migrations and exit
  int store_wait_seconds = 60;      // how long to wait for an unreachable store at start
  std::vector<std::string> import;  // --import MESH BUILD_DIR: record a build as a job and exit
};

// The flag table: one line per flag (name, target, range, help); defaults are the Flags above.
void add_flags(CLI::App& app, Flags& f) {
  flags::add_int(app, "--port", f.port, 0, 65535, "port; 0 picks a free one (see --port-file)");
  app.add_option("--host", f.host, "address to listen on; 0.0.0.0 serves the network");
  app.add_option("--data", f.data, "data directory (stipple.db, jobs/)");
  flags::add_int(app, "--workers", f.workers, 0, 256, "worker processes (-1: one per core)");
  app.add_option("--web", f.web, "the web client's files (default: found next to the binary)");
  flags::add_converted(app, "--max-upload", f.max_upload, flags::parse_size,
                       "largest upload, bytes or 512M, 2G")
      ->default_str("512M");
  app.add_option("--token", f.token, "bearer token for writes (or STIPPLE_TOKEN)");
  flags::add_int(app, "--lease-seconds", f.lease_seconds, 1, 3600, "a worker's job lease");
  app.add_option("--worker-bin", f.worker_bin, "the stipple-worker binary");
  flags::add_int(app, "--memory-mb", f.memory_mb, 64, int64_t(1) << 24, "per-job memory limit");
  flags::add_int(app, "--cpu-seconds", f.cpu_seconds, 1, int64_t(1) << 31, "per-job CPU limit");
  flags::add_int(app, "--wall-seconds", f.wall_seconds, 1, int64_t(1) << 31, "per-job wall limit");
  flags::add_int(app, "--worker-threads", f.worker_threads, 0, 256,
                 "job threads (0: cores/workers)");
  app.add_option("--port-file", f.port_file, "write the port here once listening");
  flags::add_int(app, "--events-poll-ms", f.events_poll_ms, 10, 10000, "SSE store poll period");
  app.add_option("--render-bin", f.render_bin, "the stipple binary for on-demand views");
  flags::add_int(app, "--render-concurrency", f.render_concurrency, 0, 64, "views at once");
  flags::add_int(app, "--refine-cache-bytes", f.refine_cache_bytes, 0, int64_t(1) << 50,
                 "bytes of cached refinement blocks (all jobs; least recently used go first)");
  flags::add_int(app, "--max-connections", f.max_connections, 1, 1 << 20, "open connections");
  flags::add_int(app, "--head-timeout-ms", f.head_timeout_ms, 100, 600000, "request head deadline");
  flags::add_int(app, "--idle-timeout-ms", f.idle_timeout_ms, 100, 600000, "kept-alive idle limit");
  app.add_flag("--quarantine-orphans", f.quarantine_orphans, "move unknown job folders aside");
  app.add_option("--store", f.store, "sqlite (default, in --data) or postgresql://...");
  app.add_flag("--migrate-only", f.migrate_only, "migrate the store's schema and exit");
  flags::add_int(app, "--store-wait-seconds", f.store_wait_seconds, 0, 86400,
                 "wait this long for an unreachable store at start (0: one try)");
  app.add_option("--import", f.import,
                 "MESH BUILD_DIR: record a `stipple build` of MESH as a succeeded job, print "
                 "its id and exit (use on an idle store)")
      ->expected(2);
}

// Returns false when --help was printed.
bool parse_flags(int argc, char** argv, Flags& f) {
  if (const char* t = std::getenv("STIPPLE_TOKEN")) f.token = t;
  CLI::App app{"stipple-server: the HTTP API, the web client and supervised workers",
               "stipple-server"};
  flags::configure(app);
  add_flags(app, f);
  return flags::parse(app, argc, argv);
}

fs::path exe_dir() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : self.parent_path();
}

fs::path find_worker(const Flags& f) {
  if (!f.worker_bin.empty()) return f.worker_bin;
  fs::path d = exe_dir();
  for (const fs::path& c : {d / "stipple-worker", d / ".." / "worker" / "stipple-worker"}) {
    if (fs::exists(c)) return fs::weakly_canonical(c);
  }
  throw InvalidInput("cannot find stipple-worker next to stipple-server; give --worker-bin");
}

// The `stipple` CLI that renders on-demand preview views; empty when it is not found (views off).
fs::path find_render(const Flags& f) {
  if (!f.render_bin.empty()) return f.render_bin;
  fs::path d = exe_dir();
  for (const fs::path& c : {d / "stipple", d / ".." / "worker" / "stipple"}) {
    std::error_code ec;
    if (fs::exists(c, ec)) return fs::weakly_canonical(c);
  }
  return {};
}

fs::path find_web(const Flags& f) {
  if (!f.web.empty()) return f.web;
  fs::path d = exe_dir();
  std::vector<fs::path> candidates = {d / "web", d / ".." / "web_client" / "dist",
                                      d / ".." / "share" / "stippler" / "web"};
#ifdef STIPPLE_SOURCE_DIR
  candidates.push_back(fs::path(STIPPLE_SOURCE_DIR) / "web_client" / "dist");
#endif
  for (const fs::path& c : candidates) {
    std::error_code ec;
    if (fs::exists(c / "index.html", ec)) return fs::weakly_canonical(c);
  }
  return {};
}

// Every connection holds a descriptor: lift the soft limit towards the hard one so
// --max-connections clients (and the store, workers and files) fit.
void raise_open_file_limit(int max_connections) {
  rlimit r{};
  if (getrlimit(RLIMIT_NOFILE, &r) != 0) return;
  rlim_t want = rlim_t(max_connections) + 256;
  if (r.rlim_cur >= want) return;
  r.rlim_cur = r.rlim_max == RLIM_INFINITY ? want : std::min(want, r.rlim_max);
  setrlimit(RLIMIT_NOFILE, &r);
}

// Uploads cut off by a crash stay in tmp/; an hour is far longer than any upload takes.
void remove_stale_uploads(queue::JobStore& store) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(store.tmp_dir(), ec)) {
    auto age = fs::file_time_type::clock::now() - e.last_write_time(ec);
    if (!ec && age > std::chrono::hours(1)) fs::remove_all(e.path(), ec);
  }
}

std::unique_ptr<server::WorkerSupervisor> start_supervisor(const Flags& f, queue::JobStore& store,
                                                           int cores) {
  if (f.workers <= 0) return nullptr;
  server::SupervisorParams sp;
  sp.worker_binary = find_worker(f);
  sp.data_dir = f.data;
  sp.workers = f.workers;
  int threads = f.worker_threads > 0 ? f.worker_threads : std::max(1, cores / f.workers);
  sp.worker_args = {"--lease-seconds", std::to_string(f.lease_seconds),
                    "--memory-mb",     std::to_string(f.memory_mb),
                    "--cpu-seconds",   std::to_string(f.cpu_seconds),
                    "--wall-seconds",  std::to_string(f.wall_seconds),
                    "--threads",       std::to_string(threads)};
  if (!f.store.empty()) sp.worker_args.insert(sp.worker_args.end(), {"--store", f.store});
  auto sup = std::make_unique<server::WorkerSupervisor>(sp, store);
  sup->start();
  return sup;
}

// Binds the exclusive listening socket and writes --port-file; throws when the port is taken.
int bind_port(server::http::ConnectionServer& http, const Flags& f) {
  std::string error;
  int port = http.bind_exclusive(f.host, f.port, error);
  if (port < 0) {
    throw Internal("cannot listen on " + f.host + ":" + std::to_string(f.port) + ": " + error +
                   (f.port != 0 ? " (is another stipple-server on this port?)" : ""));
  }
  if (!f.port_file.empty()) {
    write_atomically(f.port_file, [port](std::ostream& out) { out << port << "\n"; });
  }
  return port;
}

// Signals go to one thread (sigwait); every other thread, and so httplib, never sees them.
sigset_t block_signals() {
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGTERM);
  sigaddset(&sigs, SIGINT);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
  signal(SIGPIPE, SIG_IGN);
  return sigs;
}

// Serves until SIGTERM or SIGINT (or a failed listen); meanwhile requeues expired leases.
void serve_until_signal(server::http::ConnectionServer& http, queue::JobStore& store, sigset_t sigs,
                        int lease_seconds) {
  std::mutex mu;
  std::condition_variable cv;
  bool stopping = false;
  std::thread signals([&] {
    int sig = 0;
    sigwait(&sigs, &sig);
    {
      std::lock_guard lock(mu);
      stopping = true;
    }
    cv.notify_all();
    http.shutdown_all();
  });
  // Leases also expire while no worker is claiming; keep the job states honest for clients.
  std::thread reaper([&] {
    std::unique_lock lock(mu);
    while (!cv.wait_for(lock, std::chrono::milliseconds(500 * lease_seconds),
                        [&] { return stopping; })) {
      lock.unlock();
      try {
        store.requeue_expired();
      } catch (const std::exception& e) {
        std::fprintf(stderr, "stipple-server: %s\n", e.what());
      }
      lock.lock();
    }
  });

  http.listen_after_bind();
  if (!stopping) kill(getpid(), SIGTERM);  // listen failed: wake the signal thread
  signals.join();
  reaper.join();
}

// Every answer while the store is being opened: /healthz says "starting", the rest 503.
server::http::RawAnswer starting_answer(const std::string&, const std::string& target) {
  const std::string retry = "Retry-After: 1\r\nCache-Control: no-store\r\n";
  if (target.substr(0, target.find('?')) == "/healthz") {
    nlohmann::json h = {{"status", "starting"}, {"detail", "the job store is not open yet"}};
    return {503, "application/json", h.dump(), retry};
  }
  server::Problem p =
      server::make_problem(503, "the server is starting: the job store is not open yet");
  return {503, "application/problem+json", server::to_json(p).dump(), retry};
}

// From bind to the routes: answers every client with starting_answer() on a thread of its own.
class StartingGate {
 public:
  explicit StartingGate(server::http::ConnectionServer& http)
      : thread_([this, &http] { http.answer_until(done_, starting_answer); }) {}
  ~StartingGate() { open(); }
  StartingGate(const StartingGate&) = delete;
  StartingGate& operator=(const StartingGate&) = delete;
  // Stops answering; the routes answer the clients from here on (listen_after_bind).
  void open() {
    done_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::atomic<bool> done_{false};
  std::thread thread_;
};

// Opens (and migrates) the store, waiting --store-wait-seconds for one that cannot be reached
// yet; null when SIGTERM or SIGINT came meanwhile. Throws when it gives up.
std::unique_ptr<queue::JobStore> open_store_waiting(const Flags& f, const sigset_t& sigs) {
  queue::StoreWait w;
  w.give_up_ms = int64_t(f.store_wait_seconds) * 1000;
  w.program = "stipple-server";
  w.pause = [&sigs](int64_t ms) {
    timespec ts{time_t(ms / 1000), long(ms % 1000) * 1000000};
    return sigtimedwait(&sigs, nullptr, &ts) < 0;  // a signal: stop
  };
  return queue::open_store_waiting(f.store, f.data, w);
}

int import_and_exit(const Flags& f, const sigset_t& sigs) {
  std::unique_ptr<queue::JobStore> store = open_store_waiting(f, sigs);
  if (!store) return 1;
  const server::ImportResult r = server::import_build(*store, f.import[0], f.import[1]);
  std::printf("%s\n", r.id.c_str());
  if (!r.created)
    std::fprintf(stderr, "stipple-server: the store already had job %s for it\n", r.id.c_str());
  return 0;
}

int run(int argc, char** argv) {
  Flags f;
  if (!parse_flags(argc, argv, f)) return 0;
  int cores = int(std::max(1u, std::thread::hardware_concurrency()));
  if (f.workers < 0) f.workers = cores;
  sigset_t sigs = block_signals();
  if (f.migrate_only) return open_store_waiting(f, sigs) ? 0 : 1;
  if (!f.import.empty()) return import_and_exit(f, sigs);
  raise_open_file_limit(f.max_connections);
  server::http::ConnectionParams cp;
  cp.max_connections = f.max_connections;
  cp.head_timeout_ms = f.head_timeout_ms;
  cp.idle_timeout_ms = f.idle_timeout_ms;
  server::http::ConnectionServer http(cp);
  http.set_write_timeout(60, 0);  // SO_SNDTIMEO: a client that stops reading costs at most this
  int port = bind_port(http, f);  // before any worker starts: a taken port starts nothing
  StartingGate gate(http);        // /healthz: 503 "starting" until the routes are in place
  std::unique_ptr<queue::JobStore> opened = open_store_waiting(f, sigs);  // migrates
  if (!opened) {
    std::printf("stipple-server: stopped before the job store was open\n");
    return 0;
  }
  queue::JobStore& store = *opened;
  server::refuse_orphan_jobs(store, f.data, f.quarantine_orphans);
  remove_stale_uploads(store);
  std::unique_ptr<server::WorkerSupervisor> sup = start_supervisor(f, store, cores);

  server::ApiParams ap;
  ap.max_upload_bytes = f.max_upload;
  ap.token = f.token;
  ap.web_dir = find_web(f);
  ap.events_poll_ms = f.events_poll_ms;
  ap.open_connections = [&http] { return http.open_connections(); };
  std::unique_ptr<server::ViewRenderer> views;
  std::unique_ptr<server::BlockRefiner> refiner;
  if (fs::path render = find_render(f); !render.empty()) {
    server::ViewRendererParams vp;
    vp.render_binary = render;
    vp.cache_dir = f.data / "cache";
    vp.max_concurrent = f.render_concurrency;
    views = std::make_unique<server::ViewRenderer>(vp);
    ap.views = views.get();
    server::BlockRefinerParams rp;  // issue 13: the same binary and cache folder
    rp.binary = render;
    rp.cache_dir = vp.cache_dir;
    rp.max_concurrent = std::max(1, f.render_concurrency);
    rp.max_cache_bytes = f.refine_cache_bytes;
    refiner = std::make_unique<server::BlockRefiner>(rp);
    ap.refiner = refiner.get();
  }
  server::install_api(http, store, ap, sup.get());
  std::printf("stipple-server: listening on %s:%d, data %s, %d workers, web %s\n", f.host.c_str(),
              port, f.data.c_str(), f.workers,
              ap.web_dir.empty() ? "(not built)" : ap.web_dir.c_str());
  std::fflush(stdout);

  gate.open();
  serve_until_signal(http, store, sigs, f.lease_seconds);
  if (sup) sup->stop();
  std::printf("stipple-server: stopped\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stipple-server: %s\n", e.what());
    return stipple::exit_status(e);
  }
}
