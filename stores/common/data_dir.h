#pragma once
// Checks of a store's data directory that do not depend on the database engine.
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "queue/job_store.h"

namespace stipple::queue {

// The files of a store under its data directory (both stores use this layout):
//   tmp/                   uploads being received
//   jobs/<id>/input.<fmt>  the upload, renamed into place
//   jobs/<id>/attempt-<n>/ output of attempt n while it runs
//   jobs/<id>/result/      the published output of the successful attempt
// Every path built from an id checks it (Internal on an invalid id).
struct DataLayout {
  std::filesystem::path root;
  std::filesystem::path tmp() const { return root / "tmp"; }
  std::filesystem::path jobs() const { return root / "jobs"; }
  std::filesystem::path job_dir(const std::string& id) const;
  std::filesystem::path input(const JobRecord& job) const;
  std::filesystem::path result(const std::string& id) const { return job_dir(id) / "result"; }
  std::filesystem::path staging(const std::string& id, int attempt) const;
  // Creates root, tmp/ and jobs/. Throws Internal when it cannot.
  void create() const;
  // Moves a staged upload to input(job). Throws Internal (nothing left behind) when it cannot.
  void place_upload(const JobRecord& job, const std::filesystem::path& staged) const;
  // Replaces result(id) by staging(id, attempt). Throws Internal when it cannot.
  void publish(const std::string& id, int attempt) const;
};

// Base of the stores whose files follow a DataLayout: the JobStore path methods, and the clock.
class FileLayoutStore : public JobStore {
 public:
  explicit FileLayoutStore(std::filesystem::path root) : layout_{std::move(root)} {}
  std::filesystem::path tmp_dir() const override { return layout_.tmp(); }
  std::filesystem::path input_path(const JobRecord& job) const override {
    return layout_.input(job);
  }
  std::filesystem::path result_dir(const std::string& id) const override {
    return layout_.result(id);
  }
  std::filesystem::path result_file(const std::string& id, const std::string& name) const override {
    return layout_.result(id) / name;
  }
  std::filesystem::path staging_dir(const std::string& id, int attempt) const override {
    return layout_.staging(id, attempt);
  }

 protected:
  // Unix milliseconds: `injected` when set (tests), else the system clock.
  static int64_t now_ms(const std::function<int64_t()>& injected);
  DataLayout layout_;
};

// The job columns both stores select, in this order (status and fraction, then the columns of
// kJobTextFields, kJobInt64Fields and kJobIntFields); job_from_row reads them from a row with
// text(col), i64(col) and f64(col).
inline constexpr const char* kJobColumns =
    "status, fraction, id, input_format, options_json, content_key, stage, worker_id, "
    "result_json, error_json, created_ms, started_ms, finished_ms, lease_expires_ms, version, "
    "attempts, failures";
inline constexpr std::array kJobTextFields = {
    &JobRecord::id,    &JobRecord::input_format, &JobRecord::options_json, &JobRecord::content_key,
    &JobRecord::stage, &JobRecord::worker_id,    &JobRecord::result_json,  &JobRecord::error_json};
inline constexpr std::array kJobInt64Fields = {&JobRecord::created_ms, &JobRecord::started_ms,
                                               &JobRecord::finished_ms,
                                               &JobRecord::lease_expires_ms, &JobRecord::version};
inline constexpr std::array kJobIntFields = {&JobRecord::attempts, &JobRecord::failures};

template <class Row>
JobRecord job_from_row(const Row& r) {
  JobRecord j;
  j.status = job_status_from_string(r.text(0));
  j.fraction = r.f64(1);
  int col = 2;
  for (auto field : kJobTextFields) j.*field = r.text(col++);
  for (auto field : kJobInt64Fields) j.*field = r.i64(col++);
  for (auto field : kJobIntFields) j.*field = int(r.i64(col++));
  return j;
}

// Schema versions in order: migrations[n] takes a database from version n to n + 1. Each
// store's migrate() applies the ones its database lacks.
using Migrations = std::vector<std::string>;

// The types of one SQL dialect, for the table texts both stores share.
struct SqlTypes {
  const char* i64;  // 64-bit integer
  const char* i32;  // 32-bit integer
  const char* f64;  // double
};

// The columns of the first jobs table after its key, id to version, in the dialect of `types`
// (no comma after the last). Part of schema version 1 of both stores: never edit it (a schema
// change is a new migration).
std::string jobs_v1_columns(const SqlTypes& types);

// Throws Internal when a database at schema version `have` is newer than the `known` versions
// of this program.
void check_schema_version(int64_t have, size_t known);

// A fresh queued job for `nj` (random id, created at now_ms, version 1). Throws Internal on an
// input format the stores do not accept.
JobRecord new_job_record(const NewJob& nj, int64_t now_ms);

// Throws Internal unless `format` is one the stores accept ("obj", "ply", "stl", "off").
void check_input_format(const std::string& format);

// Writes, syncs and removes a small file in `dir`. Throws Internal naming the folder and the
// system's reason (read-only file system, no space left, permission denied, I/O error).
void probe_writable_dir(const std::filesystem::path& dir);

// The folders under `jobs_dir` whose names are job ids the store does not know: left by a
// database that was deleted or replaced while the jobs stayed. Other names are ignored.
std::vector<std::string> find_orphan_jobs(JobStore& store, const std::filesystem::path& jobs_dir);

// Moves the orphan folders to `quarantine_dir`/<id> (created when missing); returns how many.
int quarantine_orphan_jobs(const std::vector<std::string>& ids,
                           const std::filesystem::path& jobs_dir,
                           const std::filesystem::path& quarantine_dir);

// Removes the attempt-<n> folders of a job's folder with n <= up_to: output of attempts that
// ended. Later attempts may be running already (the job was requeued and claimed again).
void remove_attempt_dirs(const std::filesystem::path& job_dir, int up_to);

}  // namespace stipple::queue
