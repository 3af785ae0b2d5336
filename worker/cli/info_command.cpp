// `stipple info FILE [--json]`: what a hierarchy file holds. FILE is a hierarchy.drc, a mesh.drc
// or a hierarchy.ply (recognised by content, not name).
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include <algorithm>

#include <nlohmann/json.hpp>

#include "cli/arg_parser.h"
#include "cli/commands.h"
#include "errors/errors.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"

namespace stipple::cli {
namespace {

enum class Kind { kHierarchyDrc, kMeshDrc, kHierarchyPly };

Kind sniff(const std::filesystem::path& path, const std::vector<char>& head) {
  if (head.size() >= 8 && std::memcmp(head.data(), "DRACO", 5) == 0) {
    return head[7] == 1 ? Kind::kMeshDrc : Kind::kHierarchyDrc;
  }
  if (head.size() >= 4 && std::memcmp(head.data(), "ply\n", 4) == 0) return Kind::kHierarchyPly;
  throw InvalidInput(path.string() + ": not a Draco or PLY file");
}

std::vector<char> read_head(const std::filesystem::path& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InvalidInput(path.string() + ": cannot open file");
  std::vector<char> head(16);
  head.resize(std::fread(head.data(), 1, head.size(), f));
  std::fclose(f);
  return head;
}

nlohmann::json hierarchy_json(const std::filesystem::path& path, const std::string& format,
                              int version, const char* encoding, size_t points,
                              const HierarchyInfo& info) {
  nlohmann::json j;
  j["file"] = path.string();
  j["format"] = format;
  j["version"] = version;
  j["encoding"] = encoding;
  j["points"] = points;
  j["levels"] = info.level_counts.size();
  j["level_counts"] = info.level_counts;
  // prefix[l] = points to draw for levels >= l (the coarse ones come first).
  std::vector<int64_t> prefix(info.level_counts.size());
  int64_t sum = 0;
  for (size_t l = info.level_counts.size(); l-- > 0;) prefix[l] = sum += info.level_counts[l];
  j["level_prefix"] = prefix;
  j["surface_area"] = info.surface_area;
  j["bbox_min"] = info.bbox_min;
  j["bbox_max"] = info.bbox_max;
  j["seed"] = info.seed;
  // The options are JSON; show them as such when they parse.
  nlohmann::json options = nlohmann::json::parse(info.options_json, nullptr, false);
  j["options"] = options.is_discarded() ? nlohmann::json(info.options_json) : options;
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  j["bytes"] = ec ? 0 : bytes;
  return j;
}

void print_hierarchy(const nlohmann::json& j) {
  const size_t points = j["points"].get<size_t>();
  const auto bytes = j["bytes"].get<uint64_t>();
  std::printf("file          %s\n", j["file"].get<std::string>().c_str());
  std::printf("format        %s version %d (%s)\n", j["format"].get<std::string>().c_str(),
              j["version"].get<int>(), j["encoding"].get<std::string>().c_str());
  std::printf("size          %llu bytes (%.2f bytes/point)\n",
              static_cast<unsigned long long>(bytes), points ? double(bytes) / points : 0.0);
  std::printf("points        %zu in %zu levels\n", points, j["levels"].get<size_t>());
  std::printf("surface area  %.6g\n", j["surface_area"].get<double>());
  const auto lo = j["bbox_min"].get<std::array<float, 3>>();
  const auto hi = j["bbox_max"].get<std::array<float, 3>>();
  std::printf("bbox          [%g, %g, %g] .. [%g, %g, %g]\n", lo[0], lo[1], lo[2], hi[0], hi[1],
              hi[2]);
  std::printf("seed          %llu\n", static_cast<unsigned long long>(j["seed"].get<uint64_t>()));
  std::printf("options       %s\n", j["options"].dump().c_str());
  std::printf("level     points     prefix (draw the first N points for levels >= level)\n");
  const auto counts = j["level_counts"].get<std::vector<int64_t>>();
  const auto prefix = j["level_prefix"].get<std::vector<int64_t>>();
  for (size_t l = counts.size(); l-- > 0;) {
    std::printf("%5zu %10lld %10lld\n", l, static_cast<long long>(counts[l]),
                static_cast<long long>(prefix[l]));
  }
}

}  // namespace

int run_info(const Args& args) {
  constexpr const char* kUsage = "usage: stipple info FILE [--json] [--attributes]";
  ArgParser p(args, {}, {"--json", "--attributes"}, kUsage);
  if (p.help_requested()) return 0;
  if (p.positional().size() != 1) throw InvalidInput(kUsage);
  const std::filesystem::path path = p.positional()[0];
  const bool json = p.has("--json");
  nlohmann::json j;
  switch (sniff(path, read_head(path))) {
    case Kind::kHierarchyDrc: {
      const DecodedHierarchy d = read_hierarchy_drc(path);
      j = hierarchy_json(path, d.format, d.version, d.lossless ? "draco lossless" : "draco",
                         d.points.size(), d.info);
      if (p.has("--attributes")) {
        // Where the bytes go: each attribute encoded alone with the file's settings.
        DracoParams dp;
        dp.lossless = d.lossless;
        nlohmann::json per = nlohmann::json::object();
        for (const AttributeBytes& a : measure_hierarchy_drc(d.points, dp)) per[a.name] = a.bytes;
        j["attribute_bytes"] = per;
      }
      break;
    }
    case Kind::kHierarchyPly: {
      const PlyHierarchyFile f = read_hierarchy_ply_file(path);
      j = hierarchy_json(path, "stipple-hierarchy", 1, "ply", f.points.size(), f.info);
      break;
    }
    case Kind::kMeshDrc: {
      const TriangleMesh m = read_mesh_drc(path);
      j["file"] = path.string();
      j["format"] = "stipple-mesh";
      j["version"] = 1;
      j["vertices"] = m.positions.size();
      j["faces"] = m.triangles.size();
      if (!json) {
        std::printf("file          %s\nformat        stipple-mesh version 1\n", path.c_str());
        std::printf("mesh          %zu vertices, %zu triangles\n", m.positions.size(),
                    m.triangles.size());
        return 0;
      }
      break;
    }
  }
  if (json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    print_hierarchy(j);
    if (j.contains("attribute_bytes")) {
      const double n = std::max(1.0, j["points"].get<double>());
      for (const auto& [name, bytes] : j["attribute_bytes"].items()) {
        std::printf("  %-10s  %10zu bytes  %6.2f bytes/point\n", name.c_str(), bytes.get<size_t>(),
                    bytes.get<double>() / n);
      }
    }
  }
  return 0;
}

}  // namespace stipple::cli
