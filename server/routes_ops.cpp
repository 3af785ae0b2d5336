// Operations: /healthz (store reachable, workers), /metrics (Prometheus text), and "/" when the
// web client is not built (otherwise its files are mounted there).
#include <httplib.h>

#include <cstdio>
#include <sstream>

#include "routes.h"
#include "supervisor.h"

namespace stipple::server {
namespace {

namespace fs = std::filesystem;
using httplib::Request;
using httplib::Response;

// A Prometheus label value: backslash, quote and newline escaped.
std::string label(const std::string& v) {
  std::string out;
  for (char ch : v) {
    if (ch == '\\' || ch == '"') out += '\\';
    out += ch == '\n' ? std::string("\\n") : std::string(1, ch);
  }
  return out;
}

// Every worker the store heard from in the last 10 minutes, from any host (PostgreSQL).
void worker_metrics(std::ostringstream& o, queue::JobStore& store) {
  std::vector<queue::WorkerSeen> seen = store.seen_workers(10 * 60 * 1000);
  if (seen.empty()) return;
  o << "# HELP stipple_worker_heartbeat_age_seconds Since each worker's last claim or heartbeat "
       "(job: the job it held then, empty when idle).\n"
    << "# TYPE stipple_worker_heartbeat_age_seconds gauge\n";
  for (const queue::WorkerSeen& w : seen) {
    o << "stipple_worker_heartbeat_age_seconds{worker=\"" << label(w.id) << "\",job=\""
      << label(w.job_id) << "\"} " << double(w.age_ms) / 1000.0 << "\n";
  }
}

std::string metrics_text(queue::JobStore& store, const WorkerSupervisor* sup, const ApiParams& p) {
  queue::QueueCounts c = store.counts();
  std::ostringstream o;
  o << "# HELP stipple_queue_depth Jobs waiting for a worker.\n"
    << "# TYPE stipple_queue_depth gauge\n"
    << "stipple_queue_depth " << c.by_status[int(queue::JobStatus::Queued)] << "\n"
    << "# HELP stipple_jobs Jobs in the store by state.\n"
    << "# TYPE stipple_jobs gauge\n";
  for (int s = 0; s < 5; ++s) {
    o << "stipple_jobs{state=\"" << queue::to_string(queue::JobStatus(s)) << "\"} "
      << c.by_status[s] << "\n";
  }
  o << "# HELP stipple_job_seconds Run time of the succeeded jobs (last attempt).\n"
    << "# TYPE stipple_job_seconds summary\n"
    << "stipple_job_seconds_sum " << c.succeeded_seconds_sum << "\n"
    << "stipple_job_seconds_count " << c.succeeded_count << "\n";
  worker_metrics(o, store);
  if (sup) {
    int alive = 0;
    for (const WorkerInfo& w : sup->workers()) alive += w.pid != 0;
    o << "# HELP stipple_workers Supervised worker processes alive.\n"
      << "# TYPE stipple_workers gauge\n"
      << "stipple_workers " << alive << "\n"
      << "# HELP stipple_worker_restarts_total Supervised workers restarted after dying.\n"
      << "# TYPE stipple_worker_restarts_total counter\n"
      << "stipple_worker_restarts_total " << sup->restarts() << "\n";
  }
  if (p.open_connections) {
    o << "# HELP stipple_http_connections Client connections open now.\n"
      << "# TYPE stipple_http_connections gauge\n"
      << "stipple_http_connections " << p.open_connections() << "\n";
  }
  return o.str();
}

void get_healthz(Response& res, queue::JobStore& store, const WorkerSupervisor* supervisor) {
  nlohmann::json h = {{"status", "ok"}};
  try {
    store.check_writable();  // a read-only or full store is not healthy
    queue::QueueCounts c = store.counts();
    h["queued"] = c.by_status[int(queue::JobStatus::Queued)];
    h["running"] = c.by_status[int(queue::JobStatus::Running)];
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stipple-server: healthz: %s\n", e.what());  // may name files
    send_json(res, 503, {{"status", "unavailable"}, {"detail", "the job store is unavailable"}});
    return;
  }
  h["workers"] = nlohmann::json::array();
  if (supervisor) {
    for (const WorkerInfo& w : supervisor->workers()) {
      h["workers"].push_back({{"id", w.id}, {"pid", w.pid}, {"restarts", w.restarts}});
    }
  }
  res.set_header("Cache-Control", "no-store");
  send_json(res, 200, h);
}

}  // namespace

void install_ops_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p,
                        const WorkerSupervisor* supervisor) {
  queue::JobStore* st = &store;
  server.Get("/healthz", guarded([st, supervisor](const Request&, Response& res) {
               get_healthz(res, *st, supervisor);
             }));
  server.Get("/metrics", guarded([st, supervisor, p](const Request&, Response& res) {
               res.set_content(metrics_text(*st, supervisor, p),
                               "text/plain; version=0.0.4; charset=utf-8");
             }));
  std::error_code ec;
  if (!p.web_dir.empty() && fs::is_directory(p.web_dir, ec)) {
    server.set_mount_point("/", p.web_dir.string());
  } else {
    server.Get("/", [](const Request&, Response& res) {
      res.set_content(
          "<!doctype html><title>Stippler</title><p>The web client is not built. Build "
          "web_client/ (npm run build) or start stipple-server with --web DIR. The API is at "
          "<a href=\"/v1/jobs\">/v1/jobs</a>.</p>\n",
          "text/html; charset=utf-8");
    });
  }
}

}  // namespace stipple::server
