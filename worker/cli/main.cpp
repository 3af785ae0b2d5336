// `stipple`: the command line tool. Maps typed errors to exit codes in one place.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "cli/commands.h"
#include "errors/errors.h"

namespace {

constexpr const char* kUsage =
    "usage: stipple <command> [options]\n"
    "commands:\n"
    "  build MESH -o DIR [--points N] [--seed S] [--threads T] [--method graph|simplification]\n"
    "        [--lossless] [--no-tiles]   build the point hierarchy of a mesh (OBJ, PLY, STL, OFF)\n"
    "  info FILE.drc [--json]  print a hierarchy file's metadata and per-level counts\n"
    "  export FILE.drc -o FILE.ply   convert a hierarchy file to PLY\n"
    "  render DIR -o OUT.png [view options]   render a stipple drawing of a build directory\n"
    "  measure POINTS.ply --mesh MESH [--json]   spacing of every level prefix of a point set\n"
    "  tiles DIR [--check]     (re)write DIR/tiles/ from DIR's hierarchy; --check verifies them\n"
    "  refine DIR --index|--block K-X-Y-Z -o FILE   refinement blocks (finer levels on demand)\n";

struct Command {
  const char* name;
  int (*run)(const stipple::cli::Args&);
};

constexpr Command kCommands[] = {
    {"build", stipple::cli::run_build},     {"info", stipple::cli::run_info},
    {"export", stipple::cli::run_export},   {"render", stipple::cli::run_render},
    {"measure", stipple::cli::run_measure}, {"tiles", stipple::cli::run_tiles},
    {"refine", stipple::cli::run_refine},
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  stipple::cli::Args args(argv + 2, argv + argc);
  for (const Command& c : kCommands) {
    if (std::strcmp(argv[1], c.name) != 0) continue;
    try {
      return c.run(args);
    } catch (const std::exception& e) {
      const int status = stipple::exit_status(e);
      std::fprintf(stderr, "stipple %s: %s%s\n", c.name, status == 1 ? "internal error: " : "",
                   e.what());
      return status;
    }
  }
  std::fprintf(stderr, "stipple: unknown command '%s'\n%s", argv[1], kUsage);
  return 2;
}
