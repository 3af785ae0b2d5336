#pragma once
// On-demand preview views: GET /v1/jobs/{id}/preview.png?width=&azimuth=... runs `stipple render`
// in a child process (never the engine or GL in the server), caches the PNG by its canonical
// parameters, and bounds how many renders run at once.
#include <atomic>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace stipple::server {

struct ViewRendererParams {
  std::filesystem::path render_binary;  // the `stipple` CLI
  std::filesystem::path cache_dir;      // <data>/cache; one folder per job
  int max_concurrent = 2;               // more renders at once answer 503 + Retry-After; 0 = off
  int timeout_seconds = 60;             // a render running longer is killed (SIGALRM) -> 500
};

// The view options of a preview request, validated and in canonical form (sorted, numbers
// re-printed): each entry is one `stipple render` option with its value ("" for flags).
// Throws HttpProblem 400 naming the first unknown or bad parameter. Client strings never reach
// the command line as they came.
using ViewOptions = std::vector<std::pair<std::string, std::string>>;
ViewOptions parse_view_query(const std::multimap<std::string, std::string>& query);

class ViewRenderer {
 public:
  explicit ViewRenderer(ViewRendererParams params);

  // The PNG of `view` for the job whose results are in `result_dir`, rendered now or found in the
  // cache. Blocks the calling request thread only while its own child renders. Throws HttpProblem
  // 503 (with the Retry-After hint in its detail) when max_concurrent renders run, 500 when the
  // render fails or times out.
  std::filesystem::path render(const std::string& job_id, const std::filesystem::path& result_dir,
                               const ViewOptions& view);

  // Drops the cached views of a deleted job.
  void forget(const std::string& job_id);

 private:
  ViewRendererParams params_;
  std::atomic<int> running_{0};
};

}  // namespace stipple::server
