// GET /v1/jobs/{id}/<file>: the result files of a succeeded job, with strong ETags, immutable
// caching and byte ranges; preview.png with query parameters is an on-demand view.
#include <httplib.h>

#include <fstream>
#include <sstream>

#include "queue/content_hash.h"
#include "job_json.h"
#include "routes.h"
#include "view_renderer.h"

namespace stipple::server {
namespace {

namespace fs = std::filesystem;
using httplib::Request;
using httplib::Response;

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

// The file to serve and its ETag: the worker's result, or a rendered view of it.
fs::path result_file(const Request& req, Response& res, queue::JobStore& store, const ApiParams& p,
                     const std::string& id, const std::string& name, std::string& etag) {
  auto job = store.get(id);
  if (!job) raise(404, "no job " + id);
  if (job->status != queue::JobStatus::Succeeded) {
    raise(409, "job " + id + " is " + std::string(queue::to_string(job->status)) +
                   "; its files exist once it succeeded");
  }
  nlohmann::json r = nlohmann::json::parse(job->result_json, nullptr, false);
  if (r.is_discarded() || !r.contains("files") || !r["files"].contains(name)) {
    raise(404, "job " + id + " has no " + name);
  }
  etag = "\"" + r["files"][name].value("sha256", std::string()) + "\"";
  fs::path path = store.result_dir(id) / name;
  if (name == "preview.png" && !req.params.empty()) {
    // A custom view: rendered by a child `stipple render`, cached by its parameters.
    ViewOptions view = parse_view_query(req.params);
    try {
      if (!p.views) raise(503, "on-demand preview views are off on this server");
      path = p.views->render(id, store.result_dir(id), view);
    } catch (const HttpProblem& e) {
      if (e.problem().status == 503) res.set_header("Retry-After", "2");
      throw;
    }
    etag = "\"" + queue::sha256_file_hex(path) + "\"";
  }
  return path;
}

void get_result_file(const Request& req, Response& res, queue::JobStore& store,
                     const ApiParams& p) {
  std::string id = req.matches[1], name = req.matches[2];
  std::string etag;
  fs::path path = result_file(req, res, store, p, id, name, etag);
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
}

}  // namespace

void install_file_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p) {
  queue::JobStore* st = &store;
  server.Get(
      R"(/v1/jobs/([0-9a-f]{32})/(hierarchy\.drc|mesh\.drc|hierarchy\.ply|stats\.json|preview\.png|thumbnail\.png))",
      guarded([st, p](const Request& req, Response& res) { get_result_file(req, res, *st, p); }));
}

}  // namespace stipple::server
