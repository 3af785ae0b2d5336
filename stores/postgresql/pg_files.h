#pragma once
// Files kept in PostgreSQL, so API servers and workers on different hosts share nothing but the
// database URL: a job's upload ("input.<fmt>") and its published results ("result/<name>") are
// rows of job_files, their bytes chunks of kChunkBytes in job_file_chunks (bytea, stored
// uncompressed). Files stream in and out one chunk at a time: memory stays bounded by a chunk
// whatever the file's size. Each host keeps copies in a bounded local cache (FileCache).
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace stipple::queue::pg {

class Connection;

inline constexpr size_t kChunkBytes = size_t(1) << 20;

// Streams the file at `path` into the database as (`job_id`, `name`), replacing one of that
// name. Runs inside the caller's transaction when there is one. Throws Internal on a read or
// database error.
void store_file(Connection& db, const std::string& job_id, const std::string& name,
                const std::filesystem::path& path);

// Streams (`job_id`, `name`) from the database into `dest` (written to a temporary name beside
// it, synced, renamed). False when the database holds no such file. Throws Internal on errors.
bool fetch_file(Connection& db, const std::string& job_id, const std::string& name,
                const std::filesystem::path& dest);

// The names of a job's stored files that start with `prefix`.
std::vector<std::string> list_files(Connection& db, const std::string& job_id,
                                    const std::string& prefix);

// Deletes a job's stored files whose names start with `prefix` ("" : all of them).
void delete_files(Connection& db, const std::string& job_id, const std::string& prefix);

// A host's copies of stored files under the data directory's jobs/ folder (the DataLayout
// paths: jobs/<id>/input.<fmt>, jobs/<id>/result/<name>), bounded to `max_bytes`: after each
// new copy, the least recently used copies go (by modification time, which a hit refreshes)
// until the total fits. Copies used in the last `grace_ms` and the inputs of jobs with an
// attempt folder (a local worker runs them) are never removed.
class FileCache {
 public:
  FileCache(std::filesystem::path jobs_dir, uint64_t max_bytes, int64_t grace_ms = 60000)
      : jobs_(std::move(jobs_dir)), max_(max_bytes), grace_ms_(grace_ms) {}
  // Marks a copy as just used.
  static void touch(const std::filesystem::path& p);
  // A copy of `bytes` was added: removes old copies when the total exceeds the bound.
  void added(uint64_t bytes);
  // Scans the folder and removes old copies down to the bound. Returns the bytes remaining.
  uint64_t trim();

 private:
  std::filesystem::path jobs_;
  uint64_t max_;
  int64_t grace_ms_;
  std::mutex mu_;
  uint64_t total_ = 0;
  bool scanned_ = false;
};

}  // namespace stipple::queue::pg
