// `stipple build MESH -o DIR [--points N] [--seed S] [--threads T] [--method M]
//  [--relaxation ours|paper] [--lossless] [--no-tiles] [--objects FILE.json]`
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "cli/arg_parser.h"
#include "cli/commands.h"
#include "errors/errors.h"
#include "pipeline/pipeline.h"
#include "scene/scene_build.h"

namespace stipple::cli {
namespace {

// One line per stage on a terminal, rewritten in place as it advances; silent otherwise.
class TerminalProgress {
 public:
  TerminalProgress() : enabled_(isatty(STDERR_FILENO) == 1), start_(Clock::now()) {}

  void operator()(std::string_view stage, double fraction) {
    if (!enabled_) return;
    if (stage != stage_ && !stage_.empty()) std::fputc('\n', stderr);
    stage_ = std::string(stage);
    double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    std::fprintf(stderr, "\r%-16s %3d%%  %7.2fs", stage_.c_str(), int(std::lround(fraction * 100)),
                 elapsed);
    std::fflush(stderr);
  }

  ~TerminalProgress() {
    if (enabled_ && !stage_.empty()) std::fputc('\n', stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_;
  Clock::time_point start_;
  std::string stage_;
};

// `--objects FILE.json`: the job option "objects" (proto/scene-format.md): a JSON object of
// object names, each {"points": N, "style": S}. Read with a size limit; bad JSON names the file.
nlohmann::json read_objects_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput(path + ": cannot open the --objects file");
  std::string text(1 << 20, '\0');
  in.read(text.data(), std::streamsize(text.size()));
  text.resize(size_t(in.gcount()));
  if (in.peek() != std::char_traits<char>::eof())
    throw InvalidInput(path + ": the --objects file is larger than 1 MiB");
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) throw InvalidInput(path + ": the --objects file is not valid JSON");
  return j;
}

}  // namespace

int run_build(const Args& args) {
  constexpr const char* kUsage =
      "usage: stipple build MESH -o DIR [--points N] [--seed S] [--threads T] "
      "[--method graph|simplification] [--relaxation ours|paper] [--lossless] [--no-tiles] "
      "[--objects FILE.json]";
  ArgParser p(args,
              {"-o", "--output", "--points", "--seed", "--threads", "--method", "--relaxation",
               "--objects"},
              {"--lossless", "--no-tiles"}, kUsage);
  if (p.help_requested()) return 0;
  if (p.positional().size() != 1) throw InvalidInput(kUsage);
  auto out = p.get("-o") ? p.get("-o") : p.get("--output");
  if (!out) throw InvalidInput("stipple build: missing -o DIR");

  nlohmann::json j = nlohmann::json::object();
  if (p.get("--points")) j["points"] = p.get_int("--points", 0, INT64_MIN, INT64_MAX);
  if (p.get("--seed")) j["seed"] = p.get_uint("--seed", 0);
  if (p.get("--threads")) j["threads"] = p.get_int("--threads", 0, INT64_MIN, INT64_MAX);
  if (auto m = p.get("--method")) j["method"] = *m;
  if (auto r = p.get("--relaxation")) j["relaxation"] = *r;
  if (p.has("--lossless")) j["lossless"] = true;
  if (auto f = p.get("--objects")) j["objects"] = read_objects_file(*f);
  JobOptions options;
  try {
    options = job_options_from_json(j);
  } catch (const InvalidInput& e) {  // name the file the objects came from
    if (!p.get("--objects") || !j.contains("objects")) throw;
    const std::string what = e.what();
    if (what.find("'objects'") == std::string::npos) throw;
    throw InvalidInput(*p.get("--objects") + ": " + what);
  }
  if (!options.objects.empty() && !is_scene_file(p.positional()[0]))
    throw InvalidInput(p.positional()[0] + ": --objects is for scenes (.gltf, .glb, OBJ groups)");

  TerminalProgress progress;
  if (is_scene_file(p.positional()[0])) {  // glTF: one hierarchy per object (scene_build.h)
    SceneBuildResult r = build_scene(p.positional()[0], *out, options, {},
                                     [&](std::string_view s, double f) { progress(s, f); });
    std::printf("%lld points in %zu objects written to %s\n", static_cast<long long>(r.points),
                r.index["objects"].size(), out->c_str());
    return 0;
  }
  PipelineInput input{p.positional()[0], *out};
  input.tiles = !p.has("--no-tiles");
  PipelineResult r = run_pipeline(input, options,
                                  [&](std::string_view s, double f) { progress(s, f); });
  std::printf("%lld points in %d levels written to %s\n", static_cast<long long>(r.points),
              r.levels, out->c_str());
  return 0;
}

}  // namespace stipple::cli
