// GET /v1/jobs/{id}/<file>: the result files of a succeeded job, with strong ETags, immutable
// caching and byte ranges; preview.png with query parameters is an on-demand view; the tiles of
// tiles/ (index.json and <tile>.drc) the same way.
#include <httplib.h>

#include <fstream>
#include <sstream>

#include "http/byte_ranges.h"
#include "http/request_head.h"
#include "job_json.h"
#include "queue/content_hash.h"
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
  const bool vector_view = name.starts_with("view.");  // view.svg, view.pdf: always rendered
  if (!vector_view && (r.is_discarded() || !r.contains("files") || !r["files"].contains(name))) {
    raise(404, "job " + id + " has no " + name);
  }
  // ETags appended piecewise: GCC 12 warns falsely (-Wrestrict) on "\"" + s + "\"" here.
  if (!vector_view) {
    etag.assign(1, '"').append(r["files"][name].value("sha256", std::string())).push_back('"');
  }
  const bool view = (name == "preview.png" && !req.params.empty()) || vector_view;
  fs::path path = view ? fs::path() : store.result_file(id, name);
  if (view) {
    // A custom view: rendered by a child `stipple render`, cached by its parameters.
    ViewOptions view = parse_view_query(req.params);
    try {
      if (!p.views) raise(503, "on-demand preview views are off on this server");
      path = p.views->render(id, store.result_dir(id), view, view_format_of(name), req.remote_addr);
    } catch (const HttpProblem& e) {
      if (e.problem().status == 503) res.set_header("Retry-After", "2");
      throw;
    }
    etag.assign(1, '"').append(queue::sha256_file_hex(path)).push_back('"');
  }
  return path;
}

// Pieces of a 206 answer: literal bytes (multipart framing) or a slice of the file.
struct Piece {
  std::string text;  // used when `length` of the file slice is 0
  uint64_t offset = 0, length = 0;
};

void serve_pieces(Response& res, const fs::path& path, std::vector<Piece> pieces,
                  const std::string& type) {
  uint64_t total = 0;
  for (const Piece& pc : pieces) total += pc.length ? pc.length : pc.text.size();
  auto file = std::make_shared<std::ifstream>(path, std::ios::binary);
  auto parts = std::make_shared<std::vector<Piece>>(std::move(pieces));
  res.set_content_provider(size_t(total), type,
                           [file, parts](size_t offset, size_t, httplib::DataSink& sink) {
                             uint64_t at = 0;  // find the piece holding `offset`
                             for (const Piece& pc : *parts) {
                               uint64_t n = pc.length ? pc.length : pc.text.size();
                               if (offset >= at + n) {
                                 at += n;
                                 continue;
                               }
                               uint64_t skip = offset - at;
                               if (!pc.length)
                                 return sink.write(pc.text.data() + skip, size_t(n - skip));
                               std::vector<char> buf(size_t(std::min<uint64_t>(n - skip, 1 << 16)));
                               file->seekg(std::streamoff(pc.offset + skip));
                               file->read(buf.data(), std::streamsize(buf.size()));
                               auto got = size_t(file->gcount());
                               return got > 0 && sink.write(buf.data(), got);
                             }
                             return false;
                           });
}

// 200, 206 (one range, or multipart/byteranges) or 416, decided by http/byte_ranges.h.
void serve_file(const Request& req, Response& res, const fs::path& path, uint64_t size,
                const std::string& name, const std::string& etag) {
  std::string type = result_content_type(name);
  std::string range = req.get_header_value(http::kRangeField);
  // If-Range with another validator: the client's partial copy is stale, send it all.
  if (req.has_header("If-Range") && req.get_header_value("If-Range") != etag) range.clear();
  http::RangeResult r = http::decide_ranges(range, size);
  if (r.outcome == http::RangeOutcome::Unsatisfiable) {
    res.set_header("Content-Range", "bytes */" + std::to_string(size));
    raise(416,
          "the range '" + range + "' is outside the " + std::to_string(size) + " bytes of " + name);
  }
  if (r.outcome == http::RangeOutcome::Full) {
    serve_pieces(res, path, {{"", 0, size}}, type);
    return;
  }
  res.status = 206;
  if (r.ranges.size() == 1) {
    const http::ByteRange& b = r.ranges[0];
    res.set_header("Content-Range", http::content_range(b, size));
    serve_pieces(res, path, {{"", b.first, b.last - b.first + 1}}, type);
    return;
  }
  const std::string boundary = "stipple-" + queue::random_id();
  std::vector<Piece> pieces;
  for (const http::ByteRange& b : r.ranges) {
    pieces.push_back({"--" + boundary + "\r\nContent-Type: " + type +
                          "\r\nContent-Range: " + http::content_range(b, size) + "\r\n\r\n",
                      0, 0});
    pieces.push_back({"", b.first, b.last - b.first + 1});
    pieces.push_back({"\r\n", 0, 0});
  }
  pieces.push_back({"--" + boundary + "--\r\n", 0, 0});
  serve_pieces(res, path, std::move(pieces), "multipart/byteranges; boundary=" + boundary);
}

void serve_result(const Request& req, Response& res, queue::JobStore& store, const ApiParams& p,
                  const std::string& id, const std::string& name) {
  std::string etag;
  fs::path path = result_file(req, res, store, p, id, name, etag);
  res.set_header("ETag", etag);
  res.set_header("Cache-Control", "public, max-age=31536000, immutable");
  res.set_header("Accept-Ranges", "bytes");
  if (etag_matches(req.get_header_value("If-None-Match"), etag)) {
    res.status = 304;
    return;
  }
  std::error_code ec;
  uint64_t size = fs::file_size(path, ec);
  if (ec || !std::ifstream(path, std::ios::binary)) {
    raise(500, "result file " + name + " of job " + id + " is missing");
  }
  serve_file(req, res, path, size, name, etag);
}

void get_result_file(const Request& req, Response& res, queue::JobStore& store,
                     const ApiParams& p) {
  std::string id = req.matches[1], name = req.matches[2];
  // A scene object's file (proto/scene-format.md): objects/<k>/<file>, k digits only.
  if (req.matches.size() > 3)
    name = "objects/" + std::string(req.matches[2]) + "/" + std::string(req.matches[3]);
  serve_result(req, res, store, p, id, name);
}

// tiles/index.json and tiles/<tile>.drc (proto/hierarchy-format.md "Tiles"). The route admits
// only letters, digits and '-' before ".drc"; a name the job's result does not list is a 404
// before any path is built from it.
void get_tile_file(const Request& req, Response& res, queue::JobStore& store, const ApiParams& p) {
  serve_result(req, res, store, p, req.matches[1], "tiles/" + std::string(req.matches[2]));
}

}  // namespace

void install_file_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p) {
  queue::JobStore* st = &store;
  const auto result_file =
      guarded([st, p](const Request& req, Response& res) { get_result_file(req, res, *st, p); });
  const auto tile_file =
      guarded([st, p](const Request& req, Response& res) { get_tile_file(req, res, *st, p); });
  server.Get(
      R"(/v1/jobs/([0-9a-f]{32})/(hierarchy\.drc|mesh\.drc|hierarchy\.ply|stats\.json|preview\.png|thumbnail\.png|view\.svg|view\.pdf))",
      result_file);
  // Scene results: the index, the playable scene and each object's hierarchy files.
  server.Get(R"(/v1/jobs/([0-9a-f]{32})/(scene\.json|scene\.glb))", result_file);
  server.Get(
      R"(/v1/jobs/([0-9a-f]{32})/objects/([0-9]{1,6})/(hierarchy\.drc|mesh\.drc|hierarchy\.ply|stats\.json))",
      result_file);
  // The tiled hierarchy (issue 13): the index and one Draco point cloud per tile.
  server.Get(R"(/v1/jobs/([0-9a-f]{32})/tiles/(index\.json))", tile_file);
  server.Get(R"(/v1/jobs/([0-9a-f]{32})/tiles/([A-Za-z0-9-]{1,80}\.drc))", tile_file);
}

}  // namespace stipple::server
