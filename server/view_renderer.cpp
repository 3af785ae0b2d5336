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
constexpr const char* kFlags[] = {"silhouettes", "edges", "transparent"};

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

std::string read_tail(const fs::path& p, size_t max_bytes) {
  std::ifstream f(p, std::ios::binary);
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (s.size() > max_bytes) s = s.substr(s.size() - max_bytes);
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

// Runs argv with stdout to /dev/null and stderr to `err`; the child is killed by SIGALRM after
// `timeout` seconds. Returns the wait status.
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

}  // namespace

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

ViewRenderer::ViewRenderer(ViewRendererParams params) : params_(std::move(params)) {}

fs::path ViewRenderer::render(const std::string& job_id, const fs::path& result_dir,
                              const ViewOptions& view) {
  std::string canonical;
  for (const auto& [k, v] : view) canonical += k + "=" + v + "\n";
  const fs::path dir = params_.cache_dir / job_id;
  fs::path png = dir / ("view-" + queue::sha256_hex(canonical).substr(0, 32) + ".png");
  std::error_code ec;
  if (fs::exists(png, ec)) return png;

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

  fs::create_directories(dir, ec);
  if (ec) fail(500, "cannot create the preview cache");
  std::vector<std::string> args = {params_.render_binary.string(), "render", result_dir.string(),
                                   "-o", png.string()};
  for (const auto& [k, v] : view) {
    args.push_back(k);
    if (!v.empty()) args.push_back(v);
  }
  const fs::path err = dir / ("view-" + std::to_string(::getpid()) + "-" +
                              std::to_string(reinterpret_cast<uintptr_t>(&args)) + ".err");
  int status = run_child(args, err, params_.timeout_seconds);
  std::string detail = read_tail(err, 300);
  fs::remove(err, ec);
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM) {
    fail(500,
         "the preview render took longer than " + std::to_string(params_.timeout_seconds) + " s");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !fs::exists(png, ec)) {
    // The render command names the problem; the paths in it are ours, so keep only its message.
    size_t colon = detail.rfind(": ");
    fail(500, "the preview render failed" +
                  (colon == std::string::npos ? std::string() : detail.substr(colon)));
  }
  return png;
}

void ViewRenderer::forget(const std::string& job_id) {
  std::error_code ec;
  fs::remove_all(params_.cache_dir / job_id, ec);
}

}  // namespace stipple::server
