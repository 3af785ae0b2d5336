#pragma once
// Internal to stipple-server: the route installers of install_api (one per resource) and the
// few answer helpers they share. Every answer that is an error goes through problem.h.
#include <string>

#include <nlohmann/json.hpp>

#include "api.h"
#include "problem.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace stipple::server {

void send_problem(httplib::Response& res, const Problem& p);
void send_json(httplib::Response& res, int status, const nlohmann::json& j);
[[noreturn]] void raise(int status, std::string detail);

// Every route runs inside this: an exception becomes its problem+json answer.
template <typename F>
auto guarded(F f) {
  return [f](const auto& req, auto& res) {
    try {
      f(req, res);
    } catch (const std::exception& e) {
      send_problem(res, problem_from_exception(e));
    }
  };
}

// POST/GET/DELETE /v1/jobs and /v1/jobs/{id} (routes_jobs.cpp).
void install_job_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p);
// GET /v1/jobs/{id}/<result file> (routes_files.cpp).
void install_file_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p);
// GET /v1/jobs/{id}/refine/index.json and refine/{block} (routes_refine.cpp, issue 13).
void install_refine_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p);
// GET /v1/jobs/{id}/events, Server-Sent Events (routes_events.cpp).
void install_event_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p);
// /healthz, /metrics and "/" (routes_ops.cpp).
void install_ops_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p,
                        const WorkerSupervisor* supervisor);

}  // namespace stipple::server
