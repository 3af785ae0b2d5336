// `stipple refine DIR --index -o index.json` and `stipple refine DIR --block K-X-Y-Z -o OUT.drc`:
// the refinement blocks of a build directory (hierarchy/refinement_blocks.h; the server's
// /v1/jobs/{id}/refine/ routes spawn this). The index describes the grid; a block is its level-k
// points in the tile encoding (proto/hierarchy-format.md "Refinement blocks"), or an empty file
// when it has none. Same points as `stipple render` draws: the same hierarchy.drc, mesh and seed.
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/arg_parser.h"
#include "cli/commands.h"
#include "errors/errors.h"
#include "format/file_io.h"
#include "format/hierarchy_tiles.h"
#include "hierarchy/refinement_blocks.h"
#include "preview/previews.h"

namespace stipple::cli {
namespace {

constexpr const char* kRefineUsage =
    "usage: stipple refine DIR --index -o INDEX.json [--max-points N]\n"
    "       stipple refine DIR --block LEVEL-X-Y-Z -o BLOCK.drc [--max-points N] [--stats]\n";

std::string index_json(const RefinementGrid& g, int64_t max_points, uint64_t seed) {
  nlohmann::json levels = nlohmann::json::array();
  for (int k = 1; k <= g.max_levels; ++k)
    levels.push_back({{"level", k},
                      {"radius", g.level_radius[size_t(k - 1)]},
                      {"block_depth", block_depth(g, k)}});
  nlohmann::json blocks = nlohmann::json::array();
  for (const auto& b : g.level1_blocks) blocks.push_back({b[0], b[1], b[2]});
  const nlohmann::json j = {{"format", "stipple-refinement"},
                            {"version", 1},
                            {"seed", seed},
                            {"origin", {g.origin[0], g.origin[1], g.origin[2]}},
                            {"side", g.side},
                            {"depth1", g.depth1},
                            {"block_depth_offset", kBlockDepthOffset},
                            {"max_levels", g.max_levels},
                            {"max_block_points", max_points},
                            {"levels", levels},
                            {"level1_blocks", blocks}};
  return j.dump() + "\n";
}

// The block's points as one tile: a one-level hierarchy (level 0 in the file; the block's level
// is in its address), hierarchy index = rank in the block.
std::vector<char> block_bytes(PointHierarchy pts, const HierarchyInfo& info) {
  if (pts.size() == 0) return {};
  std::fill(pts.level.begin(), pts.level.end(), 0);
  TileParams tp;
  tp.root_points = std::min<int64_t>(int64_t(pts.size()), kMaxTilePoints);
  tp.tile_points = tp.root_points;
  TileSetResult t = build_tiles(pts, info, tp);
  return std::move(t.files.front().bytes);
}

}  // namespace

int run_refine(const Args& args) {
  ArgParser p(args, {"-o", "--block", "--max-points"}, {"--index", "--stats"}, kRefineUsage);
  if (p.help_requested()) return 0;
  if (p.positional().size() != 1) throw InvalidInput("expected one build directory");
  const auto out = p.get("-o");
  if (!out) throw InvalidInput("missing -o FILE");
  if (p.has("--index") == p.get("--block").has_value())
    throw InvalidInput("give one of --index, --block");
  RefinementParams params;
  params.max_points = p.get_int("--max-points", 200000, 1, kMaxTilePoints);
  const preview::BuildDirContent c = preview::load_build_dir(p.positional()[0]);
  if (!c.mesh) throw InvalidInput(p.positional()[0] + ": no mesh.drc (refinement needs the mesh)");
  if (p.has("--index")) {
    const RefinementGrid g = refinement_grid(c.points, *c.mesh, params);
    const std::string text = index_json(g, params.max_points, c.info.seed);
    write_file_atomically(*out, {text.data(), text.size()});
    return 0;
  }
  RefinementBlock block;
  if (!parse_block_id(*p.get("--block"), block))
    throw InvalidInput("--block '" + *p.get("--block") + "' is not LEVEL-X-Y-Z");
  RefinementInput in;
  in.hierarchy = &c.points;
  in.mesh = &*c.mesh;
  in.seed = c.info.seed;
  const RefinementBlockResult r = build_refinement_block(in, block, params);
  if (r.capped)
    throw InvalidInput("block " + block_id(block) + " needs more than " +
                       std::to_string(params.max_points) + " refinement points");
  const std::vector<char> bytes = block_bytes(r.points, c.info);
  write_file_atomically(*out, bytes);
  if (p.has("--stats")) {
    const nlohmann::json j = {{"block", block_id(block)},
                              {"points", r.points.size()},
                              {"built_points", r.built_points},
                              {"bytes", bytes.size()},
                              {"seconds", r.seconds}};
    std::printf("%s\n", j.dump().c_str());
  }
  return 0;
}

}  // namespace stipple::cli
