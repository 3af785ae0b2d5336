// Refinement blocks on demand (refine_blocks.h).
#include "refine_blocks.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <iterator>
#include <system_error>
#include <utility>

#include <nlohmann/json.hpp>

#include "problem.h"
#include "view_renderer.h"

namespace stipple::server {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(int status, std::string detail) {
  throw HttpProblem(make_problem(status, std::move(detail)));
}

[[noreturn]] void fail_limit(std::string detail) {
  throw HttpProblem(make_problem(problems::kLimitExceeded, std::move(detail), 422));
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

constexpr int64_t kMinFileBytes = 4096;  // what an empty or small file costs the disk

int64_t cost(const fs::path& p) {
  std::error_code ec;
  const auto n = fs::file_size(p, ec);
  return std::max<int64_t>(ec ? 0 : int64_t(n), kMinFileBytes);
}

bool is_refinement_block(const fs::path& p) { return p.extension() == ".drc"; }

}  // namespace

BlockRefiner::BlockRefiner(BlockRefinerParams params) : params_(std::move(params)) {
  // Blocks cached by an earlier run count too, the least recently modified first out.
  std::vector<std::pair<fs::file_time_type, fs::path>> found;
  std::error_code ec;
  for (const auto& job : fs::directory_iterator(params_.cache_dir, ec)) {
    std::error_code jec;
    for (const auto& e : fs::directory_iterator(job.path() / "refine", jec))
      if (e.is_regular_file(jec) && is_refinement_block(e.path()))
        found.emplace_back(e.last_write_time(jec), e.path());
  }
  std::sort(found.begin(), found.end());
  for (const auto& f : found) remember(f.second, true);
}

int64_t BlockRefiner::cached_bytes() const {
  std::lock_guard lock(cache_mu_);
  return cached_bytes_;
}

void BlockRefiner::remember(const fs::path& file, bool fresh) {
  std::lock_guard lock(cache_mu_);
  const std::string key = file.string();
  if (auto it = cached_.find(key); it != cached_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second);  // used again
    if (!fresh) return;
    cached_bytes_ -= it->second->bytes;  // made again (it had been removed behind our back)
    it->second->bytes = cost(file);
    cached_bytes_ += it->second->bytes;
  } else {
    lru_.push_front({key, cost(file)});
    cached_[key] = lru_.begin();
    cached_bytes_ += lru_.front().bytes;
  }
  // Evict from the cold end; the newest block stays even when it alone is over the cap. A file
  // already gone (its job deleted) only leaves the count.
  while (cached_bytes_ > params_.max_cache_bytes && lru_.size() > 1) {
    const Cached& old = lru_.back();
    std::error_code ec;
    fs::remove(old.path, ec);
    cached_bytes_ -= old.bytes;
    cached_.erase(old.path);
    lru_.pop_back();
  }
}

BlockAddress parse_block_address(const std::string& id) {
  int64_t v[4] = {0, 0, 0, 0};
  const char* p = id.data();
  const char* end = p + id.size();
  bool ok = true;
  for (int i = 0; i < 4 && ok; ++i) {
    if (i > 0) ok = p != end && *p++ == '-';
    if (!ok || p == end || *p < '0' || *p > '9' || (*p == '0' && p + 1 < end && p[1] != '-')) {
      ok = false;
      break;
    }
    auto [next, ec] = std::from_chars(p, end, v[i]);
    ok = ec == std::errc() && next - p <= 9;
    p = next;
  }
  if (!ok || p != end || v[0] < 1 || v[0] > 64)
    fail(400, "a refinement block is <level>-<x>-<y>-<z>.drc (level 1..64, decimal coordinates)");
  return {int(v[0]), v[1], v[2], v[3]};
}

fs::path BlockRefiner::make(const fs::path& out, const fs::path& result_dir,
                            const std::vector<std::string>& args) {
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (is_refinement_block(out)) remember(out, false);
    return out;
  }
  // Count ourselves in first, so that two racing requests cannot both pass the bound.
  if (running_.fetch_add(1) >= params_.max_concurrent) {
    running_.fetch_sub(1);
    fail(503, "the refiner is busy (" + std::to_string(params_.max_concurrent) +
                  " refinements at once); retry shortly");
  }
  struct Release {
    std::atomic<int>& n;
    ~Release() { n.fetch_sub(1); }
  } release{running_};
  fs::create_directories(out.parent_path(), ec);
  if (ec) fail(500, "cannot create the refinement cache");
  // Every child writes its own name; the rename makes the file appear whole (racing requests for
  // one block both compute it, the same bytes).
  const std::string unique =
      std::to_string(::getpid()) + "-" + std::to_string(reinterpret_cast<uintptr_t>(&ec));
  const fs::path tmp = out.string() + "." + unique + ".tmp";
  const fs::path err = out.string() + "." + unique + ".err";
  std::vector<std::string> argv = {params_.binary.string(), "refine", result_dir.string()};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.insert(argv.end(),
              {"--max-points", std::to_string(params_.max_block_points), "-o", tmp.string()});
  const int status = run_child(argv, err, params_.timeout_seconds);
  std::string detail = read_tail(err, 300);
  fs::remove(err, ec);
  const size_t colon = detail.rfind(": ");
  detail = colon == std::string::npos ? std::string() : detail.substr(colon + 2);
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM) {
    fs::remove(tmp, ec);
    fail(500, "the refinement took longer than " + std::to_string(params_.timeout_seconds) + " s");
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 2 &&
      detail.find("refinement points") != std::string::npos) {
    fs::remove(tmp, ec);
    fail_limit(detail);
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !fs::exists(tmp, ec)) {
    fs::remove(tmp, ec);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 2)
      fail(422, "this job cannot be refined" + (detail.empty() ? "" : ": " + detail));
    fail(500, "the refinement failed" + (detail.empty() ? "" : ": " + detail));
  }
  fs::rename(tmp, out, ec);
  if (ec) fail(500, "cannot store the refinement");
  if (is_refinement_block(out)) remember(out, true);
  return out;
}

fs::path BlockRefiner::index(const std::string& job_id, const fs::path& result_dir) {
  return make(params_.cache_dir / job_id / "refine" / "index.json", result_dir, {"--index"});
}

std::string BlockRefiner::block(const std::string& job_id, const fs::path& result_dir,
                                const BlockAddress& b) {
  // Checked against the job's own grid before any path or child sees the numbers.
  const nlohmann::json ix = nlohmann::json::parse(slurp(index(job_id, result_dir)), nullptr, false);
  if (ix.is_discarded() || !ix.contains("levels") || !ix["levels"].is_array())
    fail(500, "the refinement index is unreadable");
  const auto& levels = ix["levels"];
  const std::string id = std::to_string(b.level) + "-" + std::to_string(b.x) + "-" +
                         std::to_string(b.y) + "-" + std::to_string(b.z);
  if (b.level > int(levels.size()))
    fail(404,
         "block " + id + ": this job has refinement levels 1.." + std::to_string(levels.size()));
  const int depth = levels[size_t(b.level - 1)].value("block_depth", 0);
  const int64_t n = int64_t(1) << std::clamp(depth, 0, 30);
  if (b.x >= n || b.y >= n || b.z >= n)
    fail(404, "block " + id + ": coordinates at level " + std::to_string(b.level) + " are 0.." +
                  std::to_string(n - 1));
  // Opened, the file is ours even if another request evicts it now; evicted between make() and
  // the open, it is made again (the same bytes).
  const fs::path out = params_.cache_dir / job_id / "refine" / (id + ".drc");
  for (int attempt = 0; attempt < 3; ++attempt) {
    make(out, result_dir, {"--block", id});
    std::ifstream f(out, std::ios::binary);
    if (!f) continue;
    std::string body{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
    if (f.bad()) break;
    return body;
  }
  fail(500, "block " + id + ": the refinement cache lost it while it was read");
}

}  // namespace stipple::server
