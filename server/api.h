#pragma once
// The HTTP API of stipple-server (proto/openapi.yaml) on cpp-httplib. Routes only: uploads,
// limits, auth, problem+json, SSE, result downloads. No mesh is parsed and no engine runs here.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "queue/job_store.h"

namespace httplib {
class Server;
}

namespace stipple::server {

class WorkerSupervisor;
class ViewRenderer;
class BlockRefiner;

struct ApiParams {
  uint64_t max_upload_bytes = 512ull << 20;  // 413 above this, decided from Content-Length
  std::string token;                         // non-empty: writes need "Authorization: Bearer"
  std::filesystem::path web_dir;             // static files at "/"; empty: "/" says so
  int events_poll_ms = 200;                  // how often an SSE stream looks for changes
  // Renders preview.png views with query parameters; null: such requests answer 503.
  ViewRenderer* views = nullptr;
  // Computes refinement blocks (/v1/jobs/{id}/refine/...); null: they answer 503.
  BlockRefiner* refiner = nullptr;
  // Open client connections, for /metrics (stipple_http_connections); empty: not reported.
  std::function<int()> open_connections;
};

// Installs every route, the error handler and the auth/size checks on `server`.
// `supervisor` may be null (no supervised workers: /healthz and /metrics say so).
void install_api(httplib::Server& server, queue::JobStore& store, const ApiParams& params,
                 const WorkerSupervisor* supervisor);

}  // namespace stipple::server
