// GET /v1/jobs/{id}/refine/index.json and /v1/jobs/{id}/refine/{block}: the refinement blocks of a
// succeeded job (refine_blocks.h; proto/hierarchy-format.md "Refinement blocks"). Immutable like
// the result files: strong ETag (the file's SHA-256), 304; an empty block is 204.
#include <httplib.h>

#include <fstream>
#include <iterator>

#include "queue/content_hash.h"
#include "refine_blocks.h"
#include "routes.h"

namespace stipple::server {
namespace {

namespace fs = std::filesystem;
using httplib::Request;
using httplib::Response;

bool etag_listed(const std::string& if_none_match, const std::string& etag) {
  return !if_none_match.empty() &&
         (if_none_match.find(etag) != std::string::npos || if_none_match == "*");
}

// The job's result folder once it succeeded with a mesh to refine on.
fs::path refinable_job(queue::JobStore& store, const std::string& id) {
  auto job = store.get(id);
  if (!job) raise(404, "no job " + id);
  if (job->status != queue::JobStatus::Succeeded)
    raise(409, "job " + id + " is " + std::string(queue::to_string(job->status)) +
                   "; it can be refined once it succeeded");
  const nlohmann::json r = nlohmann::json::parse(job->result_json, nullptr, false);
  if (r.is_discarded() || !r.contains("files") || !r["files"].contains("mesh.drc") ||
      !r["files"].contains("hierarchy.drc"))
    raise(404, "job " + id + " has no hierarchy.drc and mesh.drc to refine");
  // Fetches the files into the local cache on PostgreSQL.
  (void)store.result_file(id, "hierarchy.drc");
  (void)store.result_file(id, "mesh.drc");
  return store.result_dir(id);
}

void get_refine(const Request& req, Response& res, queue::JobStore& store, const ApiParams& p) {
  const std::string id = req.matches[1], name = req.matches[2];
  const fs::path dir = refinable_job(store, id);
  if (!p.refiner) raise(503, "refinement is off on this server");
  std::string body;
  try {
    if (name == "index.json") {
      const fs::path path = p.refiner->index(id, dir);
      std::ifstream f(path, std::ios::binary);
      body.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
      if (!f.good() && !f.eof()) raise(500, "refinement index of job " + id + " is unreadable");
    } else {
      body = p.refiner->block(id, dir, parse_block_address(name.substr(0, name.size() - 4)));
    }
  } catch (const HttpProblem& e) {
    if (e.problem().status == 503) res.set_header("Retry-After", "1");
    throw;
  }
  std::string etag(1, '"');  // appended piecewise: GCC 12 warns falsely (-Wrestrict)
  etag.append(queue::sha256_hex(body)).push_back('"');
  res.set_header("ETag", etag);
  res.set_header("Cache-Control", "public, max-age=31536000, immutable");
  if (etag_listed(req.get_header_value("If-None-Match"), etag)) {
    res.status = 304;
    return;
  }
  if (body.empty()) {
    res.status = 204;  // a block without points
    return;
  }
  res.set_content(body, name == "index.json" ? "application/json" : "application/octet-stream");
}

}  // namespace

void install_refine_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p) {
  queue::JobStore* st = &store;
  const auto refine =
      guarded([st, p](const Request& req, Response& res) { get_refine(req, res, *st, p); });
  server.Get(R"(/v1/jobs/([0-9a-f]{32})/refine/(index\.json))", refine);
  // Any short name ending in .drc reaches the handler, so a malformed block id is a 400 problem.
  server.Get(R"(/v1/jobs/([0-9a-f]{32})/refine/([A-Za-z0-9-]{1,80}\.drc))", refine);
}

}  // namespace stipple::server
