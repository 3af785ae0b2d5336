#pragma once
// On-demand views: GET /v1/jobs/{id}/preview.png?width=&azimuth=..., view.svg and view.pdf run
// `stipple render` in a child process (never the engine or GL in the server), cache the file by
// its canonical parameters and format, and bound what a reader can make the server do: renders at
// once, cache-miss renders per client per minute, and the cache's entries and bytes (least
// recently used views are evicted).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <list>
#include <map>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace stipple::server {

struct ViewRendererParams {
  std::filesystem::path render_binary;  // the `stipple` CLI
  std::filesystem::path cache_dir;      // <data>/cache; one folder per job
  int max_concurrent = 2;               // more renders at once answer 503 + Retry-After; 0 = off
  int timeout_seconds = 60;             // a render running longer is killed (SIGALRM) -> 500
  // Finer levels on demand a close-up view may add (`stipple render --refine-points`): 500,000
  // rather than the CLI's 2,000,000 keeps a view's CPU under ~6 s (docs/BENCHMARKS.md).
  int64_t refine_points = 500000;
  // Cache bounds, over all jobs: beyond either, least recently used views are deleted.
  int max_cache_entries = 256;
  int64_t max_cache_bytes = int64_t(256) << 20;
  // New (uncached) views one client (remote address) may have rendered per minute, and all
  // clients together; beyond, 503 + Retry-After. Cached views are always served.
  int renders_per_client_per_minute = 20;
  int renders_per_minute = 120;
};

// The view options of a preview request, validated and in canonical form (sorted, numbers
// re-printed): each entry is one `stipple render` option with its value ("" for flags).
// Throws HttpProblem 400 naming the first unknown or bad parameter. Client strings never reach
// the command line as they came.
using ViewOptions = std::vector<std::pair<std::string, std::string>>;
ViewOptions parse_view_query(const std::multimap<std::string, std::string>& query);

// The file format of a view: "png", "svg" or "pdf" (the file name's extension).
enum class ViewFormat { kPng, kSvg, kPdf };
const char* view_extension(ViewFormat f);
// "view.svg" -> kSvg, "view.pdf" -> kPdf, anything else kPng.
ViewFormat view_format_of(const std::string& file_name);

// Runs argv (argv[0] a path) with stdout to /dev/null and stderr to `err`; the child is killed by
// SIGALRM after `timeout` seconds. Returns the wait status (refine_blocks.cpp shares it).
int run_child(const std::vector<std::string>& args, const std::filesystem::path& err, int timeout);
// The last `max_bytes` of a file, trailing newlines cut.
std::string read_tail(const std::filesystem::path& p, size_t max_bytes);

class ViewRenderer {
 public:
  explicit ViewRenderer(ViewRendererParams params);

  // The file of `view` in `format` for the job whose results are in `result_dir`, found in the
  // cache or rendered now for `client` (its remote address). Blocks the calling request thread
  // only while its own child renders. Throws HttpProblem 503 (Retry-After) when max_concurrent
  // renders run or the client's (or everyone's) render budget is spent, 500 when the render fails
  // or times out.
  std::filesystem::path render(const std::string& job_id, const std::filesystem::path& result_dir,
                               const ViewOptions& view, ViewFormat format = ViewFormat::kPng,
                               const std::string& client = "");

  // Drops the cached views of a deleted job.
  void forget(const std::string& job_id);

  // Views in the cache and their bytes (what the bounds hold).
  int cached_views() const;
  int64_t cached_bytes() const;

 private:
  using Clock = std::chrono::steady_clock;
  struct Entry {
    std::filesystem::path path;
    std::string job;
    int64_t bytes = 0;
  };
  // Takes one render from the budgets or throws 503; under mu_.
  void charge(const std::string& client, Clock::time_point now);
  void remember(const std::string& key, Entry e);  // under mu_; evicts beyond the bounds
  void load_existing();

  ViewRendererParams params_;
  std::atomic<int> running_{0};
  mutable std::mutex mu_;
  std::list<std::string> lru_;  // most recent first
  std::unordered_map<std::string, std::pair<Entry, std::list<std::string>::iterator>> cache_;
  int64_t bytes_ = 0;
  std::map<std::string, std::deque<Clock::time_point>> client_renders_;
  std::deque<Clock::time_point> all_renders_;
};

}  // namespace stipple::server
