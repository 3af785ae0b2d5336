// GET /v1/jobs/{id}/events: a job's changes as Server-Sent Events until it ends. Streams wait on
// the shared JobEvents notifier (one store look per watched job and period, not per stream) and
// each holds only its own connection's thread (http/connection_server.h).
#include <httplib.h>

#include <chrono>
#include <memory>

#include "http/connection_server.h"
#include "job_events.h"
#include "job_json.h"
#include "routes.h"

namespace stipple::server {
namespace {

using httplib::Request;
using httplib::Response;
using Clock = std::chrono::steady_clock;

struct StreamState {
  std::optional<queue::JobRecord> first;  // sent before any wait
  int64_t version = -1;                   // of the last state seen
  std::string last;                       // status|stage|fraction of the last event sent
  Clock::time_point last_write = Clock::now();
};

// Sends `job` unless it shows nothing new; ends the stream at a terminal state.
bool send_job(const queue::JobRecord& job, StreamState& state, httplib::DataSink& sink) {
  state.version = job.version;
  std::string key = std::string(queue::to_string(job.status)) + "|" + job.stage + "|" +
                    std::to_string(job.fraction);
  if (key == state.last) return true;
  state.last = key;
  state.last_write = Clock::now();
  std::string ev = "event: job\nid: " + std::to_string(job.version) +
                   "\ndata: " + job_to_json(job).dump() + "\n\n";
  if (!sink.write(ev.data(), ev.size())) return false;
  if (queue::is_terminal(job.status)) sink.done();
  return true;
}

// One call of the chunked content provider: waits at most 1 s, so a stopping server or a gone
// client is noticed; a comment line every 15 s keeps proxies and dead-peer detection going.
bool pump_events(JobEvents& events, const std::string& id, StreamState& state,
                 httplib::DataSink& sink) {
  if (state.first) {
    queue::JobRecord job = std::move(*state.first);
    state.first.reset();
    return send_job(job, state, sink);
  }
  auto seen = events.wait_change(id, state.version, std::chrono::seconds(1));
  if (seen && !seen->exists) {
    static const std::string ev = "event: deleted\ndata: {}\n\n";
    sink.write(ev.data(), ev.size());
    sink.done();
    return true;
  }
  if (seen) return send_job(*seen->job, state, sink);
  if (http::current_peer_closed()) return false;
  if (Clock::now() - state.last_write < std::chrono::seconds(15)) return true;
  state.last_write = Clock::now();
  static const std::string ping = ": keep-alive\n\n";
  return sink.write(ping.data(), ping.size());
}

void get_events(const Request& req, Response& res, queue::JobStore& store,
                const std::shared_ptr<JobEvents>& events) {
  std::string id = req.matches[1];
  auto state = std::make_shared<StreamState>();
  state->first = store.get(id);
  if (!state->first) raise(404, "no job " + id);
  res.set_header("Cache-Control", "no-store");
  res.set_chunked_content_provider("text/event-stream",
                                   [events, id, state](size_t, httplib::DataSink& sink) {
                                     return pump_events(*events, id, *state, sink);
                                   });
}

}  // namespace

void install_event_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p) {
  queue::JobStore* st = &store;
  // Lives as long as the route (the server); its thread ends with it.
  auto events =
      std::make_shared<JobEvents>(store, std::chrono::milliseconds(std::max(10, p.events_poll_ms)));
  server.Get(R"(/v1/jobs/([0-9a-f]{32})/events)",
             guarded([st, events](const Request& req, Response& res) {
               get_events(req, res, *st, events);
             }));
}

}  // namespace stipple::server
