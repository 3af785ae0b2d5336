#include "api.h"

#include <httplib.h>

#include "routes.h"

namespace stipple::server {

void send_problem(httplib::Response& res, const Problem& p) {
  res.status = p.status;
  res.set_content(to_json(p).dump(), "application/problem+json");
}

void send_json(httplib::Response& res, int status, const nlohmann::json& j) {
  res.status = status;
  res.set_content(j.dump(), "application/json");
}

void raise(int status, std::string detail) {
  throw HttpProblem(make_problem(status, std::move(detail)));
}

namespace {

using httplib::Request;
using httplib::Response;

bool bearer_ok(const Request& req, const std::string& token) {
  std::string h = req.get_header_value("Authorization");
  const std::string prefix = "Bearer ";
  if (h.size() != prefix.size() + token.size() || h.compare(0, prefix.size(), prefix) != 0) {
    return false;
  }
  unsigned char diff = 0;  // constant time in the token's length
  for (size_t i = 0; i < token.size(); ++i) diff |= h[prefix.size() + i] ^ token[i];
  return diff == 0;
}

bool is_write(const std::string& method) {
  return method == "POST" || method == "PUT" || method == "PATCH" || method == "DELETE";
}

// Declared size over the limit: answered from the headers, before any of the body is read.
bool over_limit(const Request& req, uint64_t max_upload) {
  if (!req.has_header("Content-Length")) return false;
  const std::string& v = req.get_header_value("Content-Length");
  uint64_t n = 0;
  for (char c : v) {
    if (c < '0' || c > '9') return false;
    if (n > (UINT64_MAX - 9) / 10) return true;
    n = n * 10 + uint64_t(c - '0');
  }
  // Multipart framing adds a little; 64 KiB of slack for it and the options.
  return n > max_upload + (64u << 10);
}

}  // namespace

void install_api(httplib::Server& server, queue::JobStore& store, const ApiParams& params,
                 const WorkerSupervisor* supervisor) {
  const ApiParams p = params;
  // The body limit httplib enforces while reading; over_limit() answers earlier from headers.
  server.set_payload_max_length(size_t(p.max_upload_bytes + (64u << 10)));

  auto precheck = [p](const Request& req, Response& res) -> bool {
    if (!p.token.empty() && is_write(req.method) && !bearer_ok(req, p.token)) {
      res.set_header("WWW-Authenticate", "Bearer");
      send_problem(res, make_problem(401, req.method + " " + req.path +
                                              " needs Authorization: Bearer <token>"));
      return false;
    }
    if (req.method == "POST" && over_limit(req, p.max_upload_bytes)) {
      // The body stays unread, so the connection ends after this (http/connection_server.h).
      send_problem(
          res, make_problem(413, "Content-Length " + req.get_header_value("Content-Length") +
                                     " is over the limit of " + std::to_string(p.max_upload_bytes) +
                                     " bytes"));
      return false;
    }
    return true;
  };
  server.set_pre_routing_handler([precheck](const Request& req, Response& res) {
    return precheck(req, res) ? httplib::Server::HandlerResponse::Unhandled
                              : httplib::Server::HandlerResponse::Handled;
  });
  // "Expect: 100-continue" clients learn about 401/413 before they send the body.
  server.set_expect_100_continue_handler([precheck](const Request& req, Response& res) {
    return precheck(req, res) ? 100 : res.status;
  });
  server.set_error_handler(
      httplib::Server::HandlerWithResponse([](const Request& req, Response& res) {
        if (!res.body.empty() || res.content_provider_) {
          return httplib::Server::HandlerResponse::Unhandled;  // the route answered already
        }
        std::string detail = res.status == 404
                                 ? "no resource at " + req.method + " " + req.path
                                 : "request failed with status " + std::to_string(res.status);
        if (res.status == 413) detail = "the request body is over the upload limit";
        send_problem(res, make_problem(res.status, detail));
        return httplib::Server::HandlerResponse::Handled;
      }));
  server.set_exception_handler([](const Request&, Response& res, std::exception_ptr ep) {
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      send_problem(res, problem_from_exception(e));
    } catch (...) {
      send_problem(res, make_problem(500, "unknown error"));
    }
  });

  install_job_routes(server, store, p);
  install_event_routes(server, store, p);
  install_file_routes(server, store, p);
  install_refine_routes(server, store, p);
  install_ops_routes(server, store, p, supervisor);
}

}  // namespace stipple::server
