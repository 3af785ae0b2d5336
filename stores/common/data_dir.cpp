#include "common/data_dir.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <system_error>
#include <utility>

#include "errors/errors.h"
#include "format/mesh_formats.h"
#include "queue/content_hash.h"

namespace stipple::queue {

namespace fs = std::filesystem;

fs::path DataLayout::job_dir(const std::string& id) const {
  if (!is_valid_id(id)) throw Internal("job store: invalid job id");
  return root / "jobs" / id;
}

fs::path DataLayout::input(const JobRecord& job) const {
  return job_dir(job.id) / ("input." + job.input_format);
}

fs::path DataLayout::staging(const std::string& id, int attempt) const {
  return job_dir(id) / ("attempt-" + std::to_string(attempt));
}

int64_t FileLayoutStore::now_ms(const std::function<int64_t()>& injected) {
  if (injected) return injected();
  using namespace std::chrono;
  return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

void DataLayout::create() const {
  std::error_code ec;
  fs::create_directories(tmp(), ec);
  if (!ec) fs::create_directories(jobs(), ec);
  if (ec) throw Internal(root.string() + ": cannot create data directory: " + ec.message());
}

void DataLayout::place_upload(const JobRecord& job, const fs::path& staged) const {
  fs::path in = input(job);
  std::error_code ec;
  fs::create_directories(in.parent_path(), ec);
  if (!ec) fs::rename(staged, in, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove_all(in.parent_path(), ignored);
    throw Internal("job store: cannot move the upload into place: " + ec.message());
  }
}

void DataLayout::publish(const std::string& id, int attempt) const {
  std::error_code ec;
  fs::remove_all(result(id), ec);
  fs::rename(staging(id, attempt), result(id), ec);
  if (ec) throw Internal("job store: cannot publish the result: " + ec.message());
}

JobRecord new_job_record(const NewJob& nj, int64_t now_ms) {
  check_input_format(nj.input_format);
  JobRecord job;
  job.id = random_id();
  job.status = JobStatus::Queued;
  job.input_format = nj.input_format;
  job.options_json = nj.options_json;
  job.content_key = nj.content_key;
  job.stage = "queued";
  job.created_ms = now_ms;
  job.version = 1;
  return job;
}

void check_input_format(const std::string& f) {
  if (!is_input_format(f)) {
    throw Internal("job store: unexpected input format '" + f + "'");
  }
}

void probe_writable_dir(const fs::path& dir) {
  fs::path probe = dir / (".write-probe-" + random_id().substr(0, 12));
  int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  auto failed = [&](const char* what) {
    int err = errno;
    if (fd >= 0) ::close(fd);
    ::unlink(probe.c_str());
    throw Internal("job store: the data folder cannot be written (" + std::string(what) + ": " +
                   std::strerror(err) + ")");
  };
  if (fd < 0) failed("create");
  // 64 KiB: enough that a nearly full disk refuses it like it would refuse a result.
  static const std::string block(64 << 10, '\0');
  size_t off = 0;
  while (off < block.size()) {
    ssize_t n = ::write(fd, block.data() + off, block.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) failed("write");
    off += size_t(n);
  }
  if (::fsync(fd) != 0) failed("sync");
  ::close(fd);
  ::unlink(probe.c_str());
}

std::vector<std::string> find_orphan_jobs(JobStore& store, const fs::path& jobs_dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(jobs_dir, ec)) {
    std::string name = e.path().filename().string();
    if (!is_valid_id(name) || !e.is_directory(ec)) continue;
    if (!store.get(name)) out.push_back(name);
  }
  return out;
}

int quarantine_orphan_jobs(const std::vector<std::string>& ids, const fs::path& jobs_dir,
                           const fs::path& quarantine_dir) {
  std::error_code ec;
  fs::create_directories(quarantine_dir, ec);
  if (ec) throw Internal("cannot create the quarantine folder: " + ec.message());
  int moved = 0;
  for (const std::string& id : ids) {
    fs::rename(jobs_dir / id, quarantine_dir / id, ec);
    if (ec) throw Internal("cannot move orphan job " + id + ": " + ec.message());
    ++moved;
  }
  return moved;
}

void remove_attempt_dirs(const fs::path& job_dir, int up_to) {
  std::error_code ec;
  std::vector<fs::path> doomed;
  for (const auto& e : fs::directory_iterator(job_dir, ec)) {
    std::string name = e.path().filename().string();
    if (!name.starts_with("attempt-")) continue;
    long n = std::strtol(name.c_str() + 8, nullptr, 10);
    if (n >= 1 && n <= up_to) doomed.push_back(e.path());
  }
  for (const auto& p : doomed) fs::remove_all(p, ec);
}

std::string jobs_v1_columns(const SqlTypes& types) {
  std::string sql = R"sql(
  id TEXT NOT NULL UNIQUE,
  status TEXT NOT NULL,
  input_format TEXT NOT NULL,
  options_json TEXT NOT NULL,
  content_key TEXT NOT NULL,
  stage TEXT NOT NULL DEFAULT 'queued',
  fraction {f64} NOT NULL DEFAULT 0,
  created_ms {i64} NOT NULL,
  started_ms {i64} NOT NULL DEFAULT 0,
  finished_ms {i64} NOT NULL DEFAULT 0,
  attempts {i32} NOT NULL DEFAULT 0,
  worker_id TEXT NOT NULL DEFAULT '',
  lease_expires_ms {i64} NOT NULL DEFAULT 0,
  result_json TEXT NOT NULL DEFAULT '',
  error_json TEXT NOT NULL DEFAULT '',
  version {i64} NOT NULL DEFAULT 0)sql";
  for (auto [key, type] :
       {std::pair{"{i64}", types.i64}, {"{i32}", types.i32}, {"{f64}", types.f64}}) {
    for (size_t at = sql.find(key); at != std::string::npos; at = sql.find(key, at)) {
      sql.replace(at, std::string_view(key).size(), type);
    }
  }
  return sql;
}

void check_schema_version(int64_t have, size_t known) {
  if (have > int64_t(known)) {
    throw Internal("job store: the database has schema version " + std::to_string(have) +
                   ", newer than this program's " + std::to_string(known));
  }
}

}  // namespace stipple::queue
