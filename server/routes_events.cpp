// GET /v1/jobs/{id}/events: a job's changes as Server-Sent Events until it ends.
#include <httplib.h>

#include <chrono>
#include <memory>
#include <thread>

#include "job_json.h"
#include "routes.h"

namespace stipple::server {
namespace {

using httplib::Request;
using httplib::Response;

struct StreamState {
  std::string last;  // status|stage|fraction of the last event sent
  int idle_ms = 0;   // since the last write
};

// One call of the chunked content provider: waits at most ~1 s for a change, so a stopping
// server is not held up; a comment line every 15 s keeps proxies and dead-peer detection going.
bool pump_events(queue::JobStore& store, const std::string& id, StreamState& state, int poll,
                 httplib::DataSink& sink) {
  for (int waited = 0; waited < 1000; waited += poll) {
    auto job = store.get(id);
    if (!job) {
      std::string ev = "event: deleted\ndata: {}\n\n";
      sink.write(ev.data(), ev.size());
      sink.done();
      return true;
    }
    std::string key = std::string(queue::to_string(job->status)) + "|" + job->stage + "|" +
                      std::to_string(job->fraction);
    if (key != state.last) {
      state.last = key;
      state.idle_ms = 0;
      std::string ev = "event: job\nid: " + std::to_string(job->version) +
                       "\ndata: " + job_to_json(*job).dump() + "\n\n";
      if (!sink.write(ev.data(), ev.size())) return false;
      if (queue::is_terminal(job->status)) sink.done();
      return true;
    }
    if (!sink.is_writable()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(poll));
    state.idle_ms += poll;
  }
  if (state.idle_ms < 15000) return true;
  state.idle_ms = 0;
  static const std::string ping = ": keep-alive\n\n";
  return sink.write(ping.data(), ping.size());
}

void get_events(const Request& req, Response& res, queue::JobStore& store, const ApiParams& p) {
  std::string id = req.matches[1];
  if (!store.get(id)) raise(404, "no job " + id);
  res.set_header("Cache-Control", "no-store");
  auto state = std::make_shared<StreamState>();
  queue::JobStore* st = &store;
  res.set_chunked_content_provider(
      "text/event-stream",
      [st, id, state, poll = std::max(10, p.events_poll_ms)](size_t, httplib::DataSink& sink) {
        return pump_events(*st, id, *state, poll, sink);
      });
}

}  // namespace

void install_event_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p) {
  queue::JobStore* st = &store;
  server.Get(R"(/v1/jobs/([0-9a-f]{32})/events)",
             guarded([st, p](const Request& req, Response& res) { get_events(req, res, *st, p); }));
}

}  // namespace stipple::server
