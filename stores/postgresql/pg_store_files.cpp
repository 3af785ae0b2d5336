// The PgStore methods of files and announcements: this host's cached copies of the database's
// files (pg_files.h) and LISTEN/NOTIFY (the jobs_notify trigger of the schema).
#include <poll.h>

#include <set>
#include <system_error>

#include "errors/errors.h"
#include "postgresql/pg_conn.h"
#include "postgresql/pg_store.h"

namespace stipple::queue {
namespace {

namespace fs = std::filesystem;
using pg::Txn;

// Waits on `channel` with the listener `conn` (connected on first use). Missed announcements
// (a first call, a lost connection, the database away) count as "everything changed".
std::vector<std::string> wait_on(std::unique_ptr<pg::Connection>& conn, const std::string& url,
                                 const char* channel, int64_t timeout_ms, bool& everything) {
  everything = false;
  try {
    if (!conn) {
      conn = std::make_unique<pg::Connection>(url);
      conn->listen({channel});
      everything = true;
      return {};
    }
    bool lost = false;
    std::vector<std::string> got = conn->wait_notifications(int(timeout_ms), lost);
    everything = lost;
    return got;
  } catch (const std::exception&) {
    // The database is away (a restart): wait as a poll would, then the caller looks itself.
    ::poll(nullptr, 0, int(timeout_ms));
    everything = true;
    return {};
  }
}

// A name the worker can have published: relative path parts (tiles/x.drc, objects/0/mesh.drc),
// none empty, none starting with '.' (so no "..").
bool is_result_name(const std::string& name) {
  if (name.empty()) return false;
  size_t start = 0;
  while (true) {
    const size_t slash = name.find('/', start);
    const std::string part = name.substr(start, slash == std::string::npos ? slash : slash - start);
    if (part.empty() || part[0] == '.') return false;
    if (slash == std::string::npos) return true;
    start = slash + 1;
  }
}

}  // namespace

void PgStore::store_upload(const JobRecord& job, const fs::path& staged) {
  std::lock_guard lock(bulk_mu_);
  Txn t(*bulk_);
  pg::store_file(*bulk_, job.id, "input." + job.input_format, staged);
  t.commit();
}

bool PgStore::cached_copy(const std::string& id, const std::string& name,
                          const fs::path& dest) const {
  std::error_code ec;
  if (fs::exists(dest, ec)) {
    pg::FileCache::touch(dest);
    return true;
  }
  {
    std::lock_guard lock(bulk_mu_);
    if (fs::exists(dest, ec)) return true;  // fetched by another thread meanwhile
    if (!pg::fetch_file(*bulk_, id, name, dest)) return false;
  }
  cache_.added(fs::file_size(dest, ec));
  return true;
}

fs::path PgStore::input_path(const JobRecord& job) const {
  fs::path p = layout_.input(job);
  if (!cached_copy(job.id, "input." + job.input_format, p)) {
    throw Internal("job store: the input of job " + job.id + " is not in the database");
  }
  return p;
}

fs::path PgStore::result_file(const std::string& id, const std::string& name) const {
  fs::path p = layout_.result(id) / name;
  if (is_result_name(name)) {
    cached_copy(id, "result/" + name, p);  // none: the caller finds no file
  }
  return p;
}

fs::path PgStore::result_dir(const std::string& id) const {
  std::vector<std::string> names;
  {
    std::lock_guard lock(bulk_mu_);
    names = pg::list_files(*bulk_, id, "result/");
  }
  // Not the tiles: a view (the caller) renders from the whole-file hierarchy, and a deep
  // hierarchy has thousands of tiles, fetched one by one when a client asks for them.
  for (const std::string& n : names) {
    if (!n.starts_with("result/tiles/")) result_file(id, n.substr(7));
  }
  return layout_.result(id);
}

JobChanges PgStore::wait_job_changes(int64_t timeout_ms) {
  std::lock_guard lock(jobs_listen_mu_);
  JobChanges out;
  std::vector<std::string> got =
      wait_on(jobs_listener_, url_, "stipple_job", timeout_ms, out.everything);
  std::set<std::string> unique(got.begin(), got.end());
  out.ids.assign(unique.begin(), unique.end());
  return out;
}

bool PgStore::wait_for_queued(int64_t timeout_ms) {
  std::lock_guard lock(queue_listen_mu_);
  bool everything = false;
  bool got = !wait_on(queue_listener_, url_, "stipple_queue", timeout_ms, everything).empty();
  return got || everything;
}

}  // namespace stipple::queue
