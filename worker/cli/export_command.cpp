// `stipple export FILE.drc -o FILE.ply`: hierarchy.drc back to the hierarchy PLY (the values as
// decoded: quantized ones stay quantized), with the metadata in `comment stipple` lines.
#include <cstdio>
#include <filesystem>
#include <string>

#include "cli/arg_parser.h"
#include "cli/commands.h"
#include "errors/errors.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"

namespace stipple::cli {

int run_export(const Args& args) {
  constexpr const char* kUsage = "usage: stipple export FILE.drc -o FILE.ply";
  ArgParser p(args, {"-o", "--output"}, {}, kUsage);
  if (p.help_requested()) return 0;
  if (p.positional().size() != 1) throw InvalidInput(kUsage);
  auto out = p.get("-o") ? p.get("-o") : p.get("--output");
  if (!out) throw InvalidInput("usage: stipple export FILE.drc -o FILE.ply (missing -o)");
  const std::filesystem::path in = p.positional()[0];
  const DecodedHierarchy d = read_hierarchy_drc(in);
  const std::filesystem::path dst = *out;
  // A missing output folder is the user's mistake, not an internal failure.
  const std::filesystem::path parent = dst.has_parent_path() ? dst.parent_path() : ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(parent, ec)) {
    throw InvalidInput(dst.string() + ": output folder does not exist");
  }
  write_hierarchy_ply(d.points, d.info, dst);
  return 0;
}

}  // namespace stipple::cli
