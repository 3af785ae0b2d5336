#include "api.h"

#include <httplib.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>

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

namespace fs = std::filesystem;
using httplib::Request;
using httplib::Response;

// The socket of a request's connection (httplib does not expose it): the one whose peer is the
// request's remote address, named the way httplib names it.
int connection_fd(const Request& req) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc/self/fd", ec)) {
    int fd = -1;
    try {
      fd = std::stoi(e.path().filename().string());
    } catch (const std::exception&) {
      continue;
    }
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    if (getpeername(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) continue;
    char host[NI_MAXHOST], port[NI_MAXSERV];
    if (getnameinfo(reinterpret_cast<sockaddr*>(&addr), len, host, sizeof host, port, sizeof port,
                    NI_NUMERICHOST | NI_NUMERICSERV) != 0) {
      continue;
    }
    if (req.remote_addr == host && std::to_string(req.remote_port) == port) return fd;
  }
  return -1;
}

// Ends a connection whose request body we refused to read, so that body is never parsed as
// further requests. Lingering close: send FIN after the answer, discard what the client still
// sends for a moment (so it can read the answer instead of a reset), then stop reading.
void linger_close(int fd) {
  shutdown(fd, SHUT_WR);
  std::vector<char> buf(1 << 16);
  auto end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  size_t discarded = 0;
  while (discarded < (64u << 20)) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                    end - std::chrono::steady_clock::now())
                    .count();
    pollfd p{fd, POLLIN, 0};
    if (left <= 0 || poll(&p, 1, int(left)) <= 0) break;
    ssize_t n = recv(fd, buf.data(), buf.size(), MSG_DONTWAIT);
    if (n <= 0) break;
    discarded += size_t(n);
  }
  shutdown(fd, SHUT_RD);  // httplib's next read sees the end and closes the socket
}

}  // namespace

void send_problem_and_close(const Request& req, Response& res, const Problem& p) {
  auto body = std::make_shared<std::string>(to_json(p).dump());
  int fd = connection_fd(req);
  auto once = std::make_shared<bool>(false);
  res.status = p.status;
  res.set_content_provider(
      body->size(), "application/problem+json",
      [body](size_t offset, size_t length, httplib::DataSink& sink) {
        return sink.write(body->data() + offset, length);
      },
      [fd, once](bool) {
        if (fd >= 0 && !*once) linger_close(fd);
        *once = true;
      });
}

namespace {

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
      // The unread body must never be parsed as further requests: the connection ends.
      send_problem_and_close(
          req, res,
          make_problem(413, "Content-Length " + req.get_header_value("Content-Length") +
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
  install_ops_routes(server, store, p, supervisor);
}

}  // namespace stipple::server
