// /v1/jobs: uploads (streamed to a temporary file, checked, queued), the job list, one job,
// cancel/delete.
#include <httplib.h>

#include <fstream>
#include <vector>

#include "errors/errors.h"
#include "job/job_options.h"
#include "job_json.h"
#include "queue/content_hash.h"
#include "routes.h"
#include "upload_bundle.h"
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

// Streams an upload into a temporary file under the data directory, hashing it and keeping its
// first bytes for the magic checks. The file is removed unless the store took it.
class UploadSink {
 public:
  UploadSink(const fs::path& tmp_dir, uint64_t max_bytes)
      : path_(tmp_dir / ("upload-" + queue::random_id())), max_(max_bytes) {
    out_.open(path_, std::ios::binary | std::ios::trunc);
    if (!out_) throw Internal("cannot create an upload file in the data folder");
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
    if (!out_) throw Internal("cannot write an upload file in the data folder");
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
  std::string files_problem;  // a refused `files` part (issue 11), for a 400
};

// The SHA-256 of a file's bytes.
std::string file_hash(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  queue::Sha256 h;
  std::vector<char> buf(1 << 16);
  while (in.read(buf.data(), std::streamsize(buf.size())) || in.gcount() > 0)
    h.update(buf.data(), size_t(in.gcount()));
  return h.hex_digest();
}

// Removes a file unless the store took it.
struct RemoveFile {
  fs::path path;
  ~RemoveFile() {
    std::error_code ec;
    if (!path.empty()) fs::remove(path, ec);
  }
};

JobOptions parse_options(const std::string& text) {
  if (text.empty()) return JobOptions{};
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) throw InvalidInput("options are not valid JSON");
  return job_options_from_json(j);
}

// Everything after the body is in: validate, dedupe, queue, answer.
void submit_upload(const Request& req, Response& res, queue::JobStore& store, UploadSink& sink,
                   const Upload& up, uint64_t max_upload, UploadBundle& bundle) {
  if (sink.too_large() || bundle.too_large()) {
    // We stopped reading mid-body; the connection ends after this answer.
    send_problem(res, make_problem(413, "the mesh is larger than the limit of " +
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
  RemoveFile packed;
  fs::path staged = sink.path();
  if (!bundle.empty()) {
    // The mesh with its `files` parts becomes one zip, unpacked by the worker (issue 11).
    if (format == "zip") raise(400, "a zip upload cannot have 'files' parts");
    packed.path = sink.path().string() + ".zip";
    bundle.pack(sink.path(), mesh_entry_name(up.filename, format), packed.path);
    format = "zip";
    mesh_hash = file_hash(packed.path);
    staged = packed.path;
  }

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
  nj.staged_input = staged;
  queue::SubmitResult r = store.submit(nj);
  res.set_header("Location", "/v1/jobs/" + r.job.id);
  send_json(res, r.created ? 202 : 200, job_to_json(r.job));
}

enum class BodyRead { Complete, OptionsTooLong, TwoMeshes, Incomplete };

// Reads the body of POST /v1/jobs (multipart with one "mesh" and an optional "options" field,
// or the raw mesh with ?options=) into `sink` and `up`. Complete only when the whole declared
// body arrived: Content-Length reached, or the chunked terminator and, for a form, its closing
// boundary seen (httplib's reader says so); a client cut off midway gets no job.
BodyRead read_upload(const Request& req, const httplib::ContentReader& reader, UploadSink& sink,
                     Upload& up, UploadBundle& bundle) {
  BodyRead refused = BodyRead::Complete;
  bool whole = false;
  if (req.is_multipart_form_data()) {
    std::string part;
    whole = reader(
        [&](const httplib::MultipartFormData& f) {
          part = f.name;
          if (part == "mesh") {
            if (up.have_mesh) {
              refused = BodyRead::TwoMeshes;  // never glued into one input
              return false;
            }
            up.have_mesh = true;
            up.filename = f.filename;
            up.content_type = f.content_type;
          }
          if (part == "files") {
            up.files_problem = bundle.begin(f.filename);
            if (!up.files_problem.empty()) return false;
          }
          return true;
        },
        [&](const char* data, size_t n) {
          if (part == "mesh") return sink.write(data, n);
          if (part == "files") return bundle.write(data, n);
          if (part == "options") {
            if (up.options_text.size() + n > kMaxOptionsBytes) {
              refused = BodyRead::OptionsTooLong;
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
    whole = reader([&](const char* data, size_t n) { return sink.write(data, n); });
  }
  if (refused != BodyRead::Complete) return refused;
  if (!up.files_problem.empty()) return BodyRead::Complete;
  return whole || sink.too_large() || bundle.too_large() ? BodyRead::Complete : BodyRead::Incomplete;
}

void post_job(const Request& req, Response& res, const httplib::ContentReader& reader,
              queue::JobStore& store, const ApiParams& p) {
  try {
    UploadSink sink(store.tmp_dir(), p.max_upload_bytes);
    UploadBundle bundle(store.tmp_dir(), p.max_upload_bytes);
    Upload up;
    switch (read_upload(req, reader, sink, up, bundle)) {
      case BodyRead::OptionsTooLong:
        raise(400, "the options field is over 64 KiB");
      case BodyRead::TwoMeshes:
        raise(400, "the multipart form has more than one 'mesh' field");
      case BodyRead::Incomplete:
        raise(400, "the upload ended before the body it declared was complete");
      case BodyRead::Complete:
        break;
    }
    if (!up.files_problem.empty()) raise(400, up.files_problem);
    submit_upload(req, res, store, sink, up, p.max_upload_bytes, bundle);
  } catch (const std::exception& e) {
    send_problem(res, problem_from_exception(e));
  }
}

// POST /v1/jobs without a body (httplib routes those here): the mesh is empty.
void post_job_without_body(const Request& req, Response& res, queue::JobStore& store,
                           const ApiParams& p) {
  UploadSink sink(store.tmp_dir(), p.max_upload_bytes);
  Upload up;
  up.content_type = req.get_header_value("Content-Type");
  up.options_text = req.get_param_value("options");
  up.have_mesh = !req.is_multipart_form_data();
  UploadBundle bundle(store.tmp_dir(), p.max_upload_bytes);
  submit_upload(req, res, store, sink, up, p.max_upload_bytes, bundle);
}

void list_jobs(const Request& req, Response& res, queue::JobStore& store) {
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
  if (!after.empty() && !queue::is_valid_id(after)) raise(400, "after must be a job id");
  auto jobs = store.list(limit, after);
  nlohmann::json out = {{"jobs", nlohmann::json::array()}, {"next", nullptr}};
  for (const auto& j : jobs) out["jobs"].push_back(job_to_json(j));
  if (int(jobs.size()) == limit) {
    out["next"] = "/v1/jobs?limit=" + std::to_string(limit) + "&after=" + jobs.back().id;
  }
  send_json(res, 200, out);
}

void get_job(const Request& req, Response& res, queue::JobStore& store) {
  auto job = store.get(req.matches[1]);
  if (!job) raise(404, "no job " + std::string(req.matches[1]));
  res.set_header("Cache-Control", "no-store");
  send_json(res, 200, job_to_json(*job));
}

void delete_job(const Request& req, Response& res, queue::JobStore& store, const ApiParams& p) {
  std::string id = req.matches[1];
  switch (store.cancel_or_delete(id)) {
    case queue::RemoveOutcome::NotFound:
      raise(404, "no job " + id);
    case queue::RemoveOutcome::Canceled:
      send_json(res, 200, job_to_json(*store.get(id)));
      return;
    case queue::RemoveOutcome::Deleted:
      if (p.views) p.views->forget(id);
      res.status = 204;
      return;
  }
}

}  // namespace

void install_job_routes(httplib::Server& server, queue::JobStore& store, const ApiParams& p) {
  queue::JobStore* st = &store;
  server.Post("/v1/jobs",
              [st, p](const Request& req, Response& res, const httplib::ContentReader& reader) {
                post_job(req, res, reader, *st, p);
              });
  server.Post("/v1/jobs", guarded([st, p](const Request& req, Response& res) {
                post_job_without_body(req, res, *st, p);
              }));
  server.Get("/v1/jobs",
             guarded([st](const Request& req, Response& res) { list_jobs(req, res, *st); }));
  server.Get(R"(/v1/jobs/([0-9a-f]{32}))",
             guarded([st](const Request& req, Response& res) { get_job(req, res, *st); }));
  server.Delete(R"(/v1/jobs/([0-9a-f]{32}))", guarded([st, p](const Request& req, Response& res) {
                  delete_job(req, res, *st, p);
                }));
}

}  // namespace stipple::server
