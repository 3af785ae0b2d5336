// Importing a `stipple build` output folder as a succeeded job (import_build.h).
#include "import_build.h"

#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <system_error>

#include "errors/errors.h"
#include "job/job_options.h"
#include "queue/content_hash.h"
#include "upload_checks.h"

namespace stipple::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json read_stats(const fs::path& dir) {
  std::error_code ec;
  for (const char* name : {"hierarchy.drc", "mesh.drc", "stats.json"}) {
    if (!fs::is_regular_file(dir / name, ec))
      throw InvalidInput(dir.string() + ": not a build folder (no " + name + ")");
  }
  std::ifstream in(dir / "stats.json", std::ios::binary);
  json j = json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("options") || !j["options"].is_object() ||
      !j.contains("points") || !j["points"].is_number_integer() || !j.contains("level_counts") ||
      !j["level_counts"].is_array())
    throw InvalidInput((dir / "stats.json").string() + ": not the stats of a build");
  return j;
}

// The content key POST /v1/jobs gives this mesh with these options.
std::string content_key(const fs::path& mesh, const std::string& format, const JobOptions& o) {
  json canonical = to_json(o);
  canonical.erase("threads");
  return queue::sha256_hex(format + "\n" + canonical.dump() + "\n" + queue::sha256_file_hex(mesh));
}

std::string mesh_format(const fs::path& mesh) {
  std::error_code ec;
  const uint64_t size = fs::file_size(mesh, ec);
  if (ec) throw InvalidInput(mesh.string() + ": cannot read: " + ec.message());
  std::ifstream in(mesh, std::ios::binary);
  std::string head(4096, '\0');
  in.read(head.data(), std::streamsize(head.size()));
  head.resize(size_t(in.gcount()));
  try {
    std::string format = detect_format("", "", mesh.filename().string());
    check_mesh_magic(format, head, size);
    return format;
  } catch (const InvalidInput& e) {
    throw InvalidInput(mesh.string() + ": " + e.what());
  }
}

// The build's files in the attempt's staging folder (hard links where the file system allows)
// and the result description the worker would write for them.
json stage_files(const fs::path& from, const fs::path& to) {
  json files = json::object();
  fs::create_directories(to);
  for (const auto& e : fs::recursive_directory_iterator(from)) {
    const std::string name = fs::relative(e.path(), from).generic_string();
    if (e.is_directory()) {
      fs::create_directories(to / name);
      continue;
    }
    if (!e.is_regular_file() || name.ends_with(".tmp") ||
        e.path().filename().string().starts_with("."))
      continue;
    std::error_code ec;
    fs::create_hard_link(e.path(), to / name, ec);
    if (ec) fs::copy_file(e.path(), to / name, fs::copy_options::overwrite_existing);
    files[name] = {{"size", e.file_size()}, {"sha256", queue::sha256_file_hex(to / name)}};
  }
  return files;
}

double seconds_of(const json& stats) {
  const json* s = stats.contains("seconds") ? &stats["seconds"] : nullptr;
  return s && s->is_object() && s->contains("total") && (*s)["total"].is_number()
             ? (*s)["total"].get<double>()
             : 0.0;
}

}  // namespace

ImportResult import_build(queue::JobStore& store, const fs::path& mesh, const fs::path& build_dir) {
  const json stats = read_stats(build_dir);
  JobOptions options;
  try {
    options = job_options_from_json(stats["options"]);
  } catch (const InvalidInput& e) {
    throw InvalidInput((build_dir / "stats.json").string() + ": " + e.what());
  }
  queue::NewJob nj;
  nj.input_format = mesh_format(mesh);
  nj.options_json = to_json(options).dump();
  nj.content_key = content_key(mesh, nj.input_format, options);
  nj.staged_input = store.tmp_dir() / ("import-" + std::to_string(::getpid()) + "-" +
                                       std::to_string(std::random_device{}()));
  fs::copy_file(mesh, nj.staged_input, fs::copy_options::overwrite_existing);
  const queue::SubmitResult r = store.submit(nj);
  std::error_code ec;
  fs::remove(nj.staged_input, ec);  // still there when an existing job was returned
  if (!r.created) return {r.job.id, false};
  const std::string worker = "import-" + std::to_string(::getpid());
  const std::optional<queue::JobRecord> job = store.claim(worker, 600000);
  if (!job || job->id != r.job.id) {
    if (job) store.release(job->id, job->attempts);
    throw Internal("import: the store has other queued jobs; import into an idle store (job " +
                   r.job.id + " stays queued and will be built)");
  }
  const fs::path staging = store.staging_dir(job->id, job->attempts);
  fs::remove_all(staging, ec);
  const json result = {{"points", stats["points"]},
                       {"levels", stats["level_counts"].size()},
                       {"seconds", seconds_of(stats)},
                       {"files", stage_files(build_dir, staging)}};
  if (!store.complete(job->id, job->attempts, result.dump()))
    throw Internal("import: the store took job " + job->id + " back before it completed");
  return {job->id, true};
}

}  // namespace stipple::server
