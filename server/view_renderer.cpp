#include "view_renderer.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <system_error>

#include "problem.h"
#include "queue/content_hash.h"

namespace stipple::server {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(int status, std::string detail) {
  throw HttpProblem(make_problem(status, std::move(detail)));
}

struct NumberParam {
  const char* name;
  double lo, hi;
  bool integer;
};

// The query parameters a client may give, mapped 1:1 onto `stipple render` options.
constexpr NumberParam kNumbers[] = {
    {"width", 16, 2048, true},      {"height", 16, 2048, true},
    {"azimuth", -360, 360, false},  {"elevation", -89.9, 89.9, false},
    {"distance", 1.05, 100, false}, {"fov", 5, 120, false},
    {"max-size", 0.25, 32, false},  {"saturation", 0, 1, false},
    {"gamma", 0.05, 20, false},     {"edge-angle", 1, 179, false},
};
constexpr const char* kFlags[] = {"silhouettes", "edges", "transparent", "ink-from-colour"};

double parse_number(const std::string& name, const std::string& v, double lo, double hi) {
  double x = 0;
  auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (v.empty() || ec != std::errc() || end != v.data() + v.size() || !std::isfinite(x) || x < lo ||
      x > hi) {
    fail(400, "preview parameter '" + name + "' must be a number in [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
  }
  return x;
}

std::string print_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

}  // namespace

std::string read_tail(const fs::path& p, size_t max_bytes) {
  std::ifstream f(p, std::ios::binary);
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (s.size() > max_bytes) s = s.substr(s.size() - max_bytes);
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

int run_child(const std::vector<std::string>& args, const fs::path& err, int timeout) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = fork();
  if (pid < 0) fail(500, "cannot start the renderer");
  if (pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    int null_fd = open("/dev/null", O_WRONLY);
    int err_fd = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (null_fd >= 0) dup2(null_fd, STDOUT_FILENO);
    if (err_fd >= 0) dup2(err_fd, STDERR_FILENO);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);  // the server blocks SIGTERM/SIGINT in its threads
    alarm(unsigned(timeout));
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

ViewOptions parse_view_query(const std::multimap<std::string, std::string>& query) {
  ViewOptions out;
  for (const auto& [key, value] : query) {
    bool known = false;
    for (const NumberParam& n : kNumbers) {
      if (key != n.name) continue;
      known = true;
      double x = parse_number(key, value, n.lo, n.hi);
      if (n.integer && x != std::floor(x))
        fail(400, "preview parameter '" + key + "' must be an integer");
      out.emplace_back("--" + key, print_number(x));
    }
    for (const char* f : kFlags) {
      if (key != f) continue;
      known = true;
      if (value == "1" || value == "true" || value.empty()) {
        out.emplace_back("--" + key, "");
      } else if (value != "0" && value != "false") {
        fail(400, "preview parameter '" + key + "' must be 1, true, 0 or false");
      }
    }
    if (key == "tone") {  // issue 11: what the darkness follows; "color" is taken for "colour"
      known = true;
      if (value != "lighting" && value != "colour" && value != "color" && value != "both")
        fail(400, "preview parameter 'tone' must be lighting, colour or both");
      out.emplace_back("--tone", value == "color" ? "colour" : value);
    }
    if (key == "light") {
      // "x,y,z" or "x,y,z,intensity": one light, numbers re-printed.
      known = true;
      std::string canonical;
      size_t start = 0, count = 0;
      while (start <= value.size() && count < 5) {
        size_t comma = value.find(',', start);
        std::string part =
            value.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (count > 0) canonical += ',';
        canonical += print_number(parse_number("light", part, -1e3, 1e3));
        ++count;
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
      if (count < 3 || count > 4) fail(400, "preview parameter 'light' must be x,y,z[,intensity]");
      out.emplace_back("--light", canonical);
    }
    if (!known) fail(400, "unknown preview parameter '" + key + "'");
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end(),
                        [](const auto& a, const auto& b) { return a.first == b.first; }),
            out.end());
  return out;
}

const char* view_extension(ViewFormat f) {
  switch (f) {
    case ViewFormat::kSvg:
      return "svg";
    case ViewFormat::kPdf:
      return "pdf";
    case ViewFormat::kPng:
      break;
  }
  return "png";
}

ViewFormat view_format_of(const std::string& file_name) {
  if (file_name.ends_with(".svg")) return ViewFormat::kSvg;
  if (file_name.ends_with(".pdf")) return ViewFormat::kPdf;
  return ViewFormat::kPng;
}

ViewRenderer::ViewRenderer(ViewRendererParams params) : params_(std::move(params)) {
  load_existing();
}

// Views cached by an earlier run count against the bounds too (oldest first by mtime).
void ViewRenderer::load_existing() {
  std::error_code ec;
  std::vector<std::pair<fs::file_time_type, Entry>> found;
  for (const auto& job : fs::directory_iterator(params_.cache_dir, ec)) {
    std::error_code jec;
    for (const auto& f : fs::directory_iterator(job.path(), jec)) {
      const std::string name = f.path().filename().string();
      if (!name.starts_with("view-") || name.ends_with(".err") || name.ends_with(".tmp")) continue;
      std::error_code fec;
      const auto bytes = int64_t(f.file_size(fec));
      const auto when = f.last_write_time(fec);
      if (!fec) found.push_back({when, {f.path(), job.path().filename().string(), bytes}});
    }
  }
  std::sort(found.begin(), found.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::lock_guard<std::mutex> lock(mu_);
  for (auto& [when, e] : found) remember(e.job + "/" + e.path.filename().string(), e);
}

void ViewRenderer::remember(const std::string& key, Entry e) {
  if (auto it = cache_.find(key); it != cache_.end()) {
    bytes_ -= it->second.first.bytes;
    lru_.erase(it->second.second);
    cache_.erase(it);
  }
  lru_.push_front(key);
  bytes_ += e.bytes;
  cache_.emplace(key, std::make_pair(std::move(e), lru_.begin()));
  // Evict the least recently used, never the view just made.
  while (lru_.size() > 1 &&
         (int64_t(lru_.size()) > params_.max_cache_entries || bytes_ > params_.max_cache_bytes)) {
    auto victim = cache_.find(lru_.back());
    std::error_code ec;
    fs::remove(victim->second.first.path, ec);
    bytes_ -= victim->second.first.bytes;
    cache_.erase(victim);
    lru_.pop_back();
  }
}

void ViewRenderer::charge(const std::string& client, Clock::time_point now) {
  const auto window = std::chrono::minutes(1);
  auto expire = [&](std::deque<Clock::time_point>& q) {
    while (!q.empty() && now - q.front() >= window) q.pop_front();
  };
  expire(all_renders_);
  auto& mine = client_renders_[client];
  expire(mine);
  auto retry_in = [&](const std::deque<Clock::time_point>& q) {
    return std::to_string(
        std::chrono::duration_cast<std::chrono::seconds>(q.front() + window - now).count() + 1);
  };
  if (int(mine.size()) >= params_.renders_per_client_per_minute)
    fail(503, "this client had " + std::to_string(mine.size()) +
                  " new views rendered in the last minute; cached views are still served, new "
                  "ones again in " +
                  retry_in(mine) + " s");
  if (int(all_renders_.size()) >= params_.renders_per_minute)
    fail(503, "the server rendered " + std::to_string(all_renders_.size()) +
                  " new views in the last minute; new ones again in " + retry_in(all_renders_) +
                  " s");
  mine.push_back(now);
  all_renders_.push_back(now);
  // Forget idle clients, so the table stays as small as the set of recent clients.
  if (client_renders_.size() > 4096)
    for (auto it = client_renders_.begin(); it != client_renders_.end();) {
      expire(it->second);
      it = it->second.empty() ? client_renders_.erase(it) : std::next(it);
    }
}

fs::path ViewRenderer::render(const std::string& job_id, const fs::path& result_dir,
                              const ViewOptions& view, ViewFormat format,
                              const std::string& client) {
  std::string canonical;
  for (const auto& [k, v] : view) canonical += k + "=" + v + "\n";
  const fs::path dir = params_.cache_dir / job_id;
  const std::string file =
      "view-" + queue::sha256_hex(canonical).substr(0, 32) + "." + view_extension(format);
  fs::path out = dir / file;
  const std::string key = job_id + "/" + file;
  std::error_code ec;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (auto it = cache_.find(key); it != cache_.end() && fs::exists(out, ec)) {
      lru_.splice(lru_.begin(), lru_, it->second.second);  // most recently used
      return out;
    }
  }
  // Count ourselves in first, so that two racing requests cannot both pass the bound.
  if (running_.fetch_add(1) >= params_.max_concurrent) {
    running_.fetch_sub(1);
    fail(503, "the preview renderer is busy (" + std::to_string(params_.max_concurrent) +
                  " views at once); retry shortly");
  }
  struct Release {
    std::atomic<int>& n;
    ~Release() { n.fetch_sub(1); }
  } release{running_};
  {
    std::lock_guard<std::mutex> lock(mu_);
    charge(client, Clock::now());
  }

  fs::create_directories(dir, ec);
  if (ec) fail(500, "cannot create the preview cache");
  std::vector<std::string> args = {params_.render_binary.string(), "render", result_dir.string(),
                                   "-o", out.string()};
  for (const auto& [k, v] : view) {
    args.push_back(k);
    if (!v.empty()) args.push_back(v);
  }
  args.push_back("--refine-points");
  args.push_back(std::to_string(params_.refine_points));
  const fs::path err = dir / ("view-" + std::to_string(::getpid()) + "-" +
                              std::to_string(reinterpret_cast<uintptr_t>(&args)) + ".err");
  int status = run_child(args, err, params_.timeout_seconds);
  std::string detail = read_tail(err, 300);
  fs::remove(err, ec);
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM) {
    fail(500,
         "the preview render took longer than " + std::to_string(params_.timeout_seconds) + " s");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !fs::exists(out, ec)) {
    // The render command names the problem; the paths in it are ours, so keep only its message.
    size_t colon = detail.rfind(": ");
    fail(500, "the preview render failed" +
                  (colon == std::string::npos ? std::string() : detail.substr(colon)));
  }
  const auto bytes = int64_t(fs::file_size(out, ec));
  std::lock_guard<std::mutex> lock(mu_);
  remember(key, {out, job_id, ec ? 0 : bytes});
  return out;
}

void ViewRenderer::forget(const std::string& job_id) {
  std::lock_guard<std::mutex> lock(mu_);
  for (auto it = lru_.begin(); it != lru_.end();) {
    auto entry = cache_.find(*it);
    if (entry->second.first.job != job_id) {
      ++it;
      continue;
    }
    bytes_ -= entry->second.first.bytes;
    cache_.erase(entry);
    it = lru_.erase(it);
  }
  std::error_code ec;
  fs::remove_all(params_.cache_dir / job_id, ec);
}

int ViewRenderer::cached_views() const {
  std::lock_guard<std::mutex> lock(mu_);
  return int(cache_.size());
}

int64_t ViewRenderer::cached_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return bytes_;
}

}  // namespace stipple::server
