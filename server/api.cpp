#include "api.h"

#include <httplib.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "errors/errors.h"
#include "job/job_options.h"
#include "job_json.h"
#include "problem.h"
#include "queue/content_hash.h"
#include "supervisor.h"
#include "upload_checks.h"
#include "view_renderer.h"

namespace stipple::server {
namespace {

namespace fs = std::filesystem;
using httplib::Request;
using httplib::Response;

constexpr size_t kHeadBytes = 4096;
constexpr size_t kMaxOptionsBytes = 64 << 10;
constexpr size_t kMaxIdempotencyKey = 200;

void send_problem(Response& res, const Problem& p) {
  res.status = p.status;
  res.set_content(to_json(p).dump(), "application/problem+json");
}

void send_json(Response& res, int status, const nlohmann::json& j) {
  res.status = status;
  res.set_content(j.dump(), "application/json");
}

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

// A problem answered without reading the request body; the connection ends after it.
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

[[noreturn]] void raise(int status, std::string detail) {
  throw HttpProblem(make_problem(status, std::move(detail)));
}

// Every route runs inside this: an exception becomes its problem+json answer.
template <typename F>
auto guarded(F f) {
  return [f](const Request& req, Response& res) {
    try {
      f(req, res);
    } catch (const std::exception& e) {
      send_problem(res, problem_from_exception(e));
    }
  };
}

// Streams an upload into a temporary file under the data directory, hashing it and keeping its
// first bytes for the magic checks. The file is removed unless the store took it.
class UploadSink {
 public:
  UploadSink(const fs::path& tmp_dir, uint64_t max_bytes)
      : path_(tmp_dir / ("upload-" + queue::random_id())), max_(max_bytes) {
    out_.open(path_, std::ios::binary | std::ios::trunc);
    if (!out_) throw Internal(path_.string() + ": cannot create upload file");
  }
  ~UploadSink() {
    out_.close();
    std::error_code ec;
    fs::remove(path_, ec);
  }
  bool write(const char* data, size_t n) {
    size_ += n;
    if (size_ > max_) {
      too_large_ = true;
      return false;
    }
    if (head_.size() < kHeadBytes) head_.append(data, std::min(n, kHeadBytes - head_.size()));
    hash_.update(data, n);
    out_.write(data, std::streamsize(n));
    return bool(out_);
  }
  // Flushes and returns the content hash.
  std::string finish() {
    out_.close();
    if (!out_) throw Internal(path_.string() + ": cannot write upload file");
    return hash_.hex_digest();
  }
  const fs::path& path() const { return path_; }
  const std::string& head() const { return head_; }
  uint64_t size() const { return size_; }
  bool too_large() const { return too_large_; }

 private:
  fs::path path_;
  uint64_t max_;
  std::ofstream out_;
  std::string head_;
  uint64_t size_ = 0;
  bool too_large_ = false;
  queue::Sha256 hash_;
};

struct Upload {
  std::string options_text;  // empty: defaults
  std::string content_type;  // of the body or of the multipart "mesh" part
  std::string filename;      // the client's name: only its extension is looked at
  bool have_mesh = false;
};

JobOptions parse_options(const std::string& text) {
  if (text.empty()) return JobOptions{};
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) throw InvalidInput("options are not valid JSON");
  return job_options_from_json(j);
}

// Everything after the body is in: validate, dedupe, queue, answer.
void submit_upload(const Request& req, Response& res, queue::JobStore& store, UploadSink& sink,
                   const Upload& up, uint64_t max_upload) {
  if (sink.too_large()) {
    // We stopped reading mid-body: the rest must not be taken for requests.
    send_problem_and_close(req, res,
                           make_problem(413, "the mesh is larger than the limit of " +
                                                 std::to_string(max_upload) + " bytes"));
    return;
  }
  JobOptions options;
  try {
    options = parse_options(up.options_text);
  } catch (const InvalidInput& e) {
    send_problem(res, problem_from_exception(e, 400));
    return;
  }
  if (req.is_multipart_form_data() && !up.have_mesh) {
    raise(400, "the multipart form has no 'mesh' file field");
  }
  if (sink.size() == 0) throw InvalidInput("the uploaded mesh is empty");
  std::string format = detect_format(req.get_param_value("format"), up.content_type, up.filename);
  check_mesh_magic(format, sink.head(), sink.size());
  std::string mesh_hash = sink.finish();

  nlohmann::json canonical = to_json(options);
  canonical.erase("threads");  // never changes the output, so it does not split the cache
  queue::NewJob nj;
  nj.input_format = format;
  nj.options_json = to_json(options).dump();
  nj.content_key = queue::sha256_hex(format + "\n" + canonical.dump() + "\n" + mesh_hash);
  nj.idempotency_key = req.get_header_value("Idempotency-Key");
  if (nj.idempotency_key.size() > kMaxIdempotencyKey) {
    raise(400, "Idempotency-Key is longer than " + std::to_string(kMaxIdempotencyKey) + " bytes");
  }
  nj.staged_input = sink.path();
  queue::SubmitResult r = store.submit(nj);
  res.set_header("Location", "/v1/jobs/" + r.job.id);
  send_json(res, r.created ? 202 : 200, job_to_json(r.job));
}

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

bool etag_matches(const std::string& if_none_match, const std::string& etag) {
  if (if_none_match.empty()) return false;
  std::stringstream ss(if_none_match);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    if (b == std::string::npos) continue;
    std::string t = item.substr(b, e - b + 1);
    if (t == "*" || t == etag || t == "W/" + etag) return true;
  }
  return false;
}

std::string metrics_text(queue::JobStore& store, const WorkerSupervisor* sup) {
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
  return o.str();
}

}  // namespace

void install_api(httplib::Server& server, queue::JobStore& store, const ApiParams& params,
                 const WorkerSupervisor* supervisor) {
  queue::JobStore* st = &store;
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

  // POST /v1/jobs with a body: streamed into a temporary file.
  server.Post(
      "/v1/jobs", [st, p](const Request& req, Response& res, const httplib::ContentReader& reader) {
        try {
          UploadSink sink(st->tmp_dir(), p.max_upload_bytes);
          Upload up;
          bool options_too_long = false;
          if (req.is_multipart_form_data()) {
            std::string part;
            reader(
                [&](const httplib::MultipartFormData& f) {
                  part = f.name;
                  if (part == "mesh") {
                    up.have_mesh = true;
                    up.filename = f.filename;
                    up.content_type = f.content_type;
                  }
                  return true;
                },
                [&](const char* data, size_t n) {
                  if (part == "mesh") return sink.write(data, n);
                  if (part == "options") {
                    if (up.options_text.size() + n > kMaxOptionsBytes) {
                      options_too_long = true;
                      return false;
                    }
                    up.options_text.append(data, n);
                  }
                  return true;
                });
          } else {
            up.have_mesh = true;
            up.content_type = req.get_header_value("Content-Type");
            up.options_text = req.get_param_value("options");
            reader([&](const char* data, size_t n) { return sink.write(data, n); });
          }
          if (options_too_long) {
            send_problem_and_close(req, res, make_problem(400, "the options field is over 64 KiB"));
            return;
          }
          submit_upload(req, res, *st, sink, up, p.max_upload_bytes);
        } catch (const std::exception& e) {
          send_problem(res, problem_from_exception(e));
        }
      });
  // POST /v1/jobs without a body (httplib routes those here): the mesh is empty.
  server.Post("/v1/jobs", guarded([st, p](const Request& req, Response& res) {
                UploadSink sink(st->tmp_dir(), p.max_upload_bytes);
                Upload up;
                up.content_type = req.get_header_value("Content-Type");
                up.options_text = req.get_param_value("options");
                up.have_mesh = !req.is_multipart_form_data();
                submit_upload(req, res, *st, sink, up, p.max_upload_bytes);
              }));

  server.Get(
      "/v1/jobs", guarded([st](const Request& req, Response& res) {
        int limit = 20;
        if (req.has_param("limit")) {
          const std::string& v = req.get_param_value("limit");
          if (v.empty() || v.size() > 4 || v.find_first_not_of("0123456789") != std::string::npos) {
            raise(400, "limit must be an integer in [1, 100]");
          }
          limit = std::stoi(v);
          if (limit < 1 || limit > 100) raise(400, "limit must be an integer in [1, 100]");
        }
        std::string after = req.get_param_value("after");
        if (!after.empty() && !queue::is_valid_id(after)) {
          raise(400, "after must be a job id");
        }
        auto jobs = st->list(limit, after);
        nlohmann::json out = {{"jobs", nlohmann::json::array()}, {"next", nullptr}};
        for (const auto& j : jobs) out["jobs"].push_back(job_to_json(j));
        if (int(jobs.size()) == limit) {
          out["next"] = "/v1/jobs?limit=" + std::to_string(limit) + "&after=" + jobs.back().id;
        }
        send_json(res, 200, out);
      }));

  server.Get(R"(/v1/jobs/([0-9a-f]{32}))", guarded([st](const Request& req, Response& res) {
               auto job = st->get(req.matches[1]);
               if (!job) raise(404, "no job " + std::string(req.matches[1]));
               res.set_header("Cache-Control", "no-store");
               send_json(res, 200, job_to_json(*job));
             }));

  server.Delete(R"(/v1/jobs/([0-9a-f]{32}))", guarded([st, p](const Request& req, Response& res) {
                  std::string id = req.matches[1];
                  switch (st->cancel_or_delete(id)) {
                    case queue::RemoveOutcome::NotFound:
                      raise(404, "no job " + id);
                    case queue::RemoveOutcome::Canceled:
                      send_json(res, 200, job_to_json(*st->get(id)));
                      return;
                    case queue::RemoveOutcome::Deleted:
                      if (p.views) p.views->forget(id);
                      res.status = 204;
                      return;
                  }
                }));

  server.Get(R"(/v1/jobs/([0-9a-f]{32})/events)",
             guarded([st, p](const Request& req, Response& res) {
               std::string id = req.matches[1];
               if (!st->get(id)) raise(404, "no job " + id);
               res.set_header("Cache-Control", "no-store");
               struct Stream {
                 std::string last;  // status|stage|fraction of the last event sent
                 int idle_ms = 0;   // since the last write
               };
               auto state = std::make_shared<Stream>();
               res.set_chunked_content_provider(
                   "text/event-stream", [st, id, state, poll = std::max(10, p.events_poll_ms)](
                                            size_t, httplib::DataSink& sink) {
                     // Each call waits at most ~1 s, so a stopping server is not held up;
                     // a comment line every 15 s keeps proxies and dead-peer detection going.
                     for (int waited = 0; waited < 1000; waited += poll) {
                       auto job = st->get(id);
                       if (!job) {
                         std::string ev = "event: deleted\ndata: {}\n\n";
                         sink.write(ev.data(), ev.size());
                         sink.done();
                         return true;
                       }
                       std::string key = std::string(queue::to_string(job->status)) + "|" +
                                         job->stage + "|" + std::to_string(job->fraction);
                       if (key != state->last) {
                         state->last = key;
                         state->idle_ms = 0;
                         std::string ev = "event: job\nid: " + std::to_string(job->version) +
                                          "\ndata: " + job_to_json(*job).dump() + "\n\n";
                         if (!sink.write(ev.data(), ev.size())) return false;
                         if (queue::is_terminal(job->status)) sink.done();
                         return true;
                       }
                       if (!sink.is_writable()) return false;
                       std::this_thread::sleep_for(std::chrono::milliseconds(poll));
                       state->idle_ms += poll;
                     }
                     if (state->idle_ms < 15000) return true;
                     state->idle_ms = 0;
                     static const std::string ping = ": keep-alive\n\n";
                     return sink.write(ping.data(), ping.size());
                   });
             }));

  server.Get(
      R"(/v1/jobs/([0-9a-f]{32})/(hierarchy\.drc|mesh\.drc|hierarchy\.ply|stats\.json|preview\.png|thumbnail\.png))",
      guarded([st, p](const Request& req, Response& res) {
        std::string id = req.matches[1], name = req.matches[2];
        auto job = st->get(id);
        if (!job) raise(404, "no job " + id);
        if (job->status != queue::JobStatus::Succeeded) {
          raise(409, "job " + id + " is " + std::string(queue::to_string(job->status)) +
                         "; its files exist once it succeeded");
        }
        nlohmann::json r = nlohmann::json::parse(job->result_json, nullptr, false);
        if (r.is_discarded() || !r.contains("files") || !r["files"].contains(name)) {
          raise(404, "job " + id + " has no " + name);
        }
        std::string etag = "\"" + r["files"][name].value("sha256", std::string()) + "\"";
        fs::path path = st->result_dir(id) / name;
        if (name == "preview.png" && !req.params.empty()) {
          // A custom view: rendered by a child `stipple render`, cached by its parameters.
          ViewOptions view = parse_view_query(req.params);
          try {
            if (!p.views) raise(503, "on-demand preview views are off on this server");
            path = p.views->render(id, st->result_dir(id), view);
          } catch (const HttpProblem& e) {
            if (e.problem().status == 503) res.set_header("Retry-After", "2");
            throw;
          }
          etag = "\"" + queue::sha256_file_hex(path) + "\"";
        }
        res.set_header("ETag", etag);
        res.set_header("Cache-Control", "public, max-age=31536000, immutable");
        res.set_header("Accept-Ranges", "bytes");
        if (etag_matches(req.get_header_value("If-None-Match"), etag)) {
          res.status = 304;
          return;
        }
        auto file = std::make_shared<std::ifstream>(path, std::ios::binary);
        std::error_code ec;
        uint64_t size = fs::file_size(path, ec);
        if (!*file || ec) raise(500, "result file " + name + " of job " + id + " is missing");
        for (const auto& [first, last] : req.ranges) {
          // httplib slices ranges but does not refuse the ones past the end.
          bool suffix = first < 0;
          if ((suffix && last <= 0) || (!suffix && uint64_t(first) >= size)) {
            res.set_header("Content-Range", "bytes */" + std::to_string(size));
            raise(416, "range " + std::to_string(first) + "-" +
                           (last < 0 ? std::string() : std::to_string(last)) + " is outside the " +
                           std::to_string(size) + " bytes of " + name);
          }
        }
        res.set_content_provider(size_t(size), result_content_type(name),
                                 [file](size_t offset, size_t length, httplib::DataSink& sink) {
                                   std::vector<char> buf(std::min<size_t>(length, 1 << 16));
                                   file->seekg(std::streamoff(offset));
                                   file->read(buf.data(), std::streamsize(buf.size()));
                                   auto got = size_t(file->gcount());
                                   if (got == 0) return false;
                                   return sink.write(buf.data(), got);
                                 });
      }));

  server.Get("/healthz", guarded([st, supervisor](const Request&, Response& res) {
               nlohmann::json h = {{"status", "ok"}};
               try {
                 st->check_writable();  // a read-only or full store is not healthy
                 queue::QueueCounts c = st->counts();
                 h["queued"] = c.by_status[int(queue::JobStatus::Queued)];
                 h["running"] = c.by_status[int(queue::JobStatus::Running)];
               } catch (const std::exception& e) {
                 send_json(res, 503, {{"status", "unavailable"}, {"detail", e.what()}});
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
             }));

  server.Get("/metrics", guarded([st, supervisor](const Request&, Response& res) {
               res.set_content(metrics_text(*st, supervisor),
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
