#pragma once
// Refinement blocks on demand (issue 13, deep zoom in the browser): GET
// /v1/jobs/{id}/refine/index.json and /v1/jobs/{id}/refine/<level>-<x>-<y>-<z>.drc run
// `stipple refine` in a child process (the same engine code as `stipple render`; never in the
// server), cache the file in the job's cache folder (<data>/cache/<job>/refine/, removed with the
// job) and bound what a reader can make the server do: refinements at once (503 + Retry-After
// beyond), a cap on the points of one block (422 beyond), a time limit per child, block ids
// checked against the job's own index before any child runs, and the bytes of cached blocks over
// all jobs (least recently used evicted; an evicted block is computed again, the same bytes)
// (proto/hierarchy-format.md, "Refinement blocks").
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <list>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace stipple::server {

struct BlockRefinerParams {
  std::filesystem::path binary;       // the `stipple` CLI
  std::filesystem::path cache_dir;    // <data>/cache; <job>/refine/ under it
  int max_concurrent = 2;             // refinements at once (index or block); beyond: 503
  int timeout_seconds = 60;           // a child running longer is killed -> 500
  int64_t max_block_points = 200000;  // points one block may need (coarser levels included)
  // Bytes of cached block files over all jobs (each counts at least 4096); beyond, the least
  // recently used blocks are deleted (the one just made always stays). index.json files are kept.
  int64_t max_cache_bytes = int64_t(512) << 20;
};

// A block address "k-x-y-z" checked against a job's refinement index.
struct BlockAddress {
  int level = 0;
  int64_t x = 0, y = 0, z = 0;
};

// Parses "<k>-<x>-<y>-<z>" (decimal, no signs or leading zeros). Throws HttpProblem 400.
BlockAddress parse_block_address(const std::string& id);

class BlockRefiner {
 public:
  // Counts the blocks already cached under params.cache_dir (oldest modification first).
  explicit BlockRefiner(BlockRefinerParams params);

  // The job's refinement index.json (made on first use). Throws HttpProblem 503 when busy, 500
  // when the child fails, 422 when the build cannot be refined (no mesh).
  std::filesystem::path index(const std::string& job_id, const std::filesystem::path& result_dir);
  // The block's bytes: its Draco point cloud, or empty when it has no points. Throws HttpProblem
  // 404 when the block lies outside the job's grid (level or coordinates), 422 beyond the cap,
  // 503 when busy, 500 when the child fails.
  std::string block(const std::string& job_id, const std::filesystem::path& result_dir,
                    const BlockAddress& block);
  // Bytes the cached blocks count now (<= max_cache_bytes but for the newest block).
  int64_t cached_bytes() const;

 private:
  struct Cached {
    std::string path;
    int64_t bytes = 0;
  };
  // A block file was made (or found, `fresh` false): most recently used now; evicts beyond the cap.
  void remember(const std::filesystem::path& file, bool fresh);

  // Runs `stipple refine <result_dir> <args> -o <out>` once per missing file under the bound.
  std::filesystem::path make(const std::filesystem::path& out,
                             const std::filesystem::path& result_dir,
                             const std::vector<std::string>& args);

  BlockRefinerParams params_;
  std::atomic<int> running_{0};
  mutable std::mutex cache_mu_;
  std::list<Cached> lru_;  // most recently used first
  std::unordered_map<std::string, std::list<Cached>::iterator> cached_;
  int64_t cached_bytes_ = 0;
};

}  // namespace stipple::server
