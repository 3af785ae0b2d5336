#include "format/hierarchy_tiles.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "errors/errors.h"
#include "format/file_io.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"
#include "format_test_util.h"
#include "mesh_generators.h"
#include "pipeline/pipeline.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& tag) {
  fs::path d =
      fs::temp_directory_path() / ("stipple_tiles_test_" + std::to_string(::getpid()) + "_" + tag);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A real build: the engine's hierarchy of a unit sphere (the shape the tile rules are made for).
struct Built {
  fs::path dir;
  DecodedHierarchy drc;
};

const Built& sphere_build() {
  static const Built b = [] {
    Built out;
    out.dir = temp_dir("sphere");
    test::write_obj(test::make_icosphere(3), out.dir / "sphere.obj");
    JobOptions o;
    o.points = 30000;
    o.seed = 5;
    run_pipeline({out.dir / "sphere.obj", out.dir / "out"}, o);
    out.drc = read_hierarchy_drc(out.dir / "out" / "hierarchy.drc");
    return out;
  }();
  return b;
}

double angle_deg(const std::array<float, 3>& a, const std::array<float, 3>& b) {
  double d = 0, la = 0, lb = 0;
  for (int k = 0; k < 3; ++k) {
    d += double(a[k]) * b[k];
    la += double(a[k]) * a[k];
    lb += double(b[k]) * b[k];
  }
  return std::acos(std::clamp(d / std::sqrt(la * lb), -1.0, 1.0)) * 180.0 / M_PI;
}

TEST(HierarchyTiles, BuildWritesTilesWhoseMergeIsTheHierarchyInOrderWithinTheStatedBounds) {
  const Built& b = sphere_build();
  const TileSet set = read_tiles(b.dir / "out" / "tiles");
  const TileIndex& ix = set.index;
  // Compare with the exact values the build had (hierarchy.ply), which the tiles were cut from;
  // the cut of the hierarchy places every tile point.
  PointHierarchy ply = read_hierarchy_ply(b.dir / "out" / "hierarchy.ply");
  const PointHierarchy m = merge_tiles(set, ply);
  ASSERT_EQ(m.size(), b.drc.points.size());
  // Bounds of each point: those of its tile.
  std::vector<double> pos_err(m.size()), rad_err(m.size());
  const std::vector<TileCut> cuts = cut_tiles(ply);
  ASSERT_EQ(cuts.size(), ix.tiles.size());
  for (size_t t = 0; t < cuts.size(); ++t) {
    EXPECT_EQ(set.tiles[t].position_error, ix.tiles[t].position_error);
    for (uint32_t i : cuts[t].points) {
      pos_err[i] = ix.tiles[t].position_error;
      rad_err[i] = ix.tiles[t].radius_error;
    }
  }
  double worst_angle = 0;
  for (size_t i = 0; i < m.size(); ++i) {
    ASSERT_EQ(m.level[i], ply.level[i]) << i;
    for (int k = 0; k < 3; ++k)
      ASSERT_LE(std::abs(m.position[i][k] - ply.position[i][k]), pos_err[i]) << i;
    ASSERT_LE(std::abs(m.radius[i] - ply.radius[i]), rad_err[i]) << i;
    // The stated position bound is at most 1/8 of the point's radius.
    ASSERT_LE(pos_err[i], ply.radius[i] / 8.0 * 1.0001) << i;
    ASSERT_LE(rad_err[i], ply.radius[i] / 256.0 * 1.01) << i;
    worst_angle = std::max(worst_angle, angle_deg(m.normal[i], ply.normal[i]));
  }
  EXPECT_LE(worst_angle, ix.normal_error_deg);
  // Level order holds after the merge; radius order holds up to the radius bounds.
  for (size_t i = 1; i < m.size(); ++i) {
    ASSERT_LE(m.level[i], m.level[i - 1]);
    ASSERT_LE(m.radius[i], m.radius[i - 1] + rad_err[i] + rad_err[i - 1]);
  }
}

TEST(HierarchyTiles, IndexIsConsistentAndRootIsSmallAndHoldsTheCoarsestLevels) {
  const Built& b = sphere_build();
  const fs::path dir = b.dir / "out" / "tiles";
  const TileIndex ix = read_tiles(dir).index;
  ASSERT_GT(ix.tiles.size(), 3u);
  const TileEntry& root = ix.tiles[0];
  EXPECT_EQ(root.id, "root");
  EXPECT_LE(root.bytes, 64u * 1024u);
  EXPECT_EQ(root.level_max, int(ix.level_counts.size()) - 1);
  EXPECT_EQ(ix.root_points, TileParams{}.root_points);
  EXPECT_EQ(ix.tile_points, TileParams{}.tile_points);
  // The root is a prefix: whole coarsest levels.
  int64_t coarse = 0;
  for (int l = root.level_min; l <= root.level_max; ++l) coarse += ix.level_counts[size_t(l)];
  EXPECT_EQ(root.points, coarse);
  int64_t total = 0;
  uint64_t bytes = 0;
  for (const TileEntry& e : ix.tiles) {
    total += e.points;
    bytes += e.bytes;
    EXPECT_EQ(fs::file_size(dir / e.file()), e.bytes);
    if (e.id != "root") {
      EXPECT_EQ(e.level_min, e.level_max) << e.id;  // one level per finer tile
      EXPECT_LE(e.points, TileParams{}.tile_points) << e.id;
    }
    for (int k = 0; k < 3; ++k) EXPECT_LE(e.bbox_min[k], e.bbox_max[k]);
  }
  EXPECT_EQ(total, ix.point_count);
  // Every file in tiles/ is named in the index, plus index.json.
  size_t files = 0;
  for (const auto& f : fs::directory_iterator(dir)) files += f.path().extension() == ".drc";
  EXPECT_EQ(files, ix.tiles.size());
  // The compact goal (issue 13): at most 6 bytes a point over all tiles (no colour here).
  EXPECT_LE(double(bytes) / double(ix.point_count), 6.0);
}

TEST(HierarchyTiles, SameHierarchyGivesTheSameBytesAndTheCliRewritesThem) {
  const Built& b = sphere_build();
  const fs::path dir = b.dir / "out" / "tiles";
  const std::vector<char> before = read_whole_file(dir / "index.json");
  const PointHierarchy ply = read_hierarchy_ply(b.dir / "out" / "hierarchy.ply");
  const TileSetResult again = build_tiles(ply, b.drc.info);
  EXPECT_EQ(std::string(before.begin(), before.end()), again.index_json);
  for (const TileFile& f : again.files) EXPECT_EQ(read_whole_file(dir / f.name), f.bytes) << f.name;
}

TEST(HierarchyTiles, FinerTilesCoverSmallerRegions) {
  const Built& b = sphere_build();
  const TileIndex ix = read_tiles(b.dir / "out" / "tiles").index;
  // Mean bbox extent per level: finer levels have more, smaller tiles.
  std::vector<double> extent(ix.level_counts.size(), 0), count(ix.level_counts.size(), 0);
  for (const TileEntry& e : ix.tiles) {
    if (e.id == "root") continue;
    double x = 0;
    for (int k = 0; k < 3; ++k) x = std::max(x, double(e.bbox_max[k] - e.bbox_min[k]));
    extent[size_t(e.level_min)] += x;
    count[size_t(e.level_min)] += 1;
  }
  ASSERT_GT(count[0], 1);
  for (size_t l = 1; l < extent.size(); ++l) {
    if (count[l] == 0) continue;
    EXPECT_LT(extent[0] / count[0], extent[l] / count[l]) << l;
  }
}

TEST(HierarchyTiles, CorruptTilesAndIndexesAreInvalidInput) {
  const Built& b = sphere_build();
  const fs::path dir = b.dir / "out" / "tiles";
  const std::vector<char> root = read_whole_file(dir / "root.drc");
  for (size_t cut = 0; cut < root.size(); cut += std::max<size_t>(1, root.size() / 97)) {
    EXPECT_THROW(decode_tile(std::span<const char>(root.data(), cut)), InvalidInput) << cut;
  }
  for (size_t bit = 0; bit < std::min<size_t>(root.size() * 8, 4000); bit += 7) {
    std::vector<char> flipped = root;
    flipped[bit / 8] = char(flipped[bit / 8] ^ (1 << (bit % 8)));
    try {
      decode_tile(flipped);
    } catch (const InvalidInput&) {
    }
  }
  const std::vector<char> text = read_whole_file(dir / "index.json");
  const std::string good(text.begin(), text.end());
  EXPECT_NO_THROW(parse_tile_index(good));
  nlohmann::json j = nlohmann::json::parse(good);
  auto refused = [](const nlohmann::json& x) {
    EXPECT_THROW(parse_tile_index(x.dump()), InvalidInput) << x.dump().substr(0, 200);
  };
  nlohmann::json k = j;
  k["tiles"][1]["id"] = "../../etc/passwd";
  refused(k);
  k = j;
  k["tiles"][1]["points"] = int64_t(1) << 40;
  refused(k);
  k = j;
  k["point_count"] = 7;
  refused(k);
  k = j;
  k["tiles"].erase(1);
  refused(k);
  EXPECT_THROW(parse_tile_index("{"), InvalidInput);
  EXPECT_THROW(parse_tile_index(good.substr(0, good.size() / 2)), InvalidInput);
}

TEST(HierarchyTiles, TileIdsAreOnlyWhatAWriterProduces) {
  EXPECT_TRUE(is_valid_tile_id("root"));
  EXPECT_TRUE(is_valid_tile_id("L0-k"));
  EXPECT_TRUE(is_valid_tile_id("L12-k0101"));
  EXPECT_FALSE(is_valid_tile_id("L012-k0"));
  EXPECT_FALSE(is_valid_tile_id("L1024-k0"));
  EXPECT_FALSE(is_valid_tile_id("L99999999999-k0"));
  EXPECT_FALSE(is_valid_tile_id("L1-k2"));
  EXPECT_FALSE(is_valid_tile_id("../root"));
  EXPECT_FALSE(is_valid_tile_id("L1-k" + std::string(65, '0')));
  EXPECT_FALSE(is_valid_tile_id(""));
}

TEST(HierarchyTiles, ColourTravelsWithThePoints) {
  const TriangleMesh mesh = test::make_icosphere(2);
  PointHierarchy h = test::make_test_hierarchy(mesh, 9000, 3);
  h.albedo.resize(h.size());
  h.colour.resize(h.size());
  for (size_t i = 0; i < h.size(); ++i) {
    h.albedo[i] = uint8_t(i * 7);
    h.colour[i] = {uint8_t(i), uint8_t(i * 3), uint8_t(i * 5)};
  }
  const fs::path dir = temp_dir("colour");
  write_tiles(build_tiles(h, test::make_test_info(h, mesh)), dir);
  const PointHierarchy m = merge_tiles(read_tiles(dir), h);
  EXPECT_EQ(m.albedo, h.albedo);
  EXPECT_EQ(m.colour, h.colour);
}

// A two-level hierarchy of n level-0 points on the unit square (radius ~ 1/sqrt(n), as a build
// gives) and n/4 level-1 points of twice the radius, in hierarchy order.
PointHierarchy square_hierarchy(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const float r0 = 1.0f / std::sqrt(float(n));
  std::vector<float> radii;
  for (size_t i = 0; i < n / 4; ++i) radii.push_back(2 * r0 * (0.92f + 0.16f * unit(rng)));
  for (size_t i = 0; i < n; ++i) radii.push_back(r0 * (0.92f + 0.16f * unit(rng)));
  std::sort(radii.begin(), radii.end(), std::greater<float>());
  PointHierarchy h;
  h.resize(radii.size());
  for (size_t i = 0; i < radii.size(); ++i) {
    h.position[i] = {unit(rng), unit(rng), 0.0f};
    h.normal[i] = {0.0f, 0.0f, 1.0f};
    h.radius[i] = radii[i];
    h.level[i] = i < n / 4 ? 1 : 0;
    h.face[i] = 0;
    h.uv[i] = {0.0f, 0.0f};
  }
  return h;
}

uint64_t total_bytes(const TileSetResult& t) {
  uint64_t b = 0;
  for (const TileFile& f : t.files) b += f.bytes.size();
  return b;
}

// Acceptance 3 at any size: nothing in a tile grows with the number of tiles of its level (the
// hierarchy index, which costs log2(tiles) bits a point, is not stored), so 16x the points in 16x
// the tiles (768 level-0 points each at both sizes) cost the same bytes a point (format version 1
// stored the index: +14% here).
TEST(HierarchyTiles, BytesPerPointDoNotGrowWithTheTilesOfALevel) {
  TileParams p;
  p.root_points = 256;
  p.tile_points = 1024;
  const PointHierarchy small = square_hierarchy(768 * 16, 3);
  const PointHierarchy large = square_hierarchy(768 * 256, 4);
  const TileSetResult a = build_tiles(small, {}, p), b = build_tiles(large, {}, p);
  ASSERT_GE(b.files.size(), 12 * a.files.size());
  const double bpp_small = double(total_bytes(a)) / double(small.size());
  const double bpp_large = double(total_bytes(b)) / double(large.size());
  EXPECT_LE(bpp_large, 1.02 * bpp_small) << bpp_small << " " << bpp_large;
}

TEST(HierarchyTiles, MergeRefusesTheTilesOfAnotherHierarchy) {
  const PointHierarchy h = square_hierarchy(4096, 5);
  TileParams p;
  p.root_points = 256;
  p.tile_points = 512;
  const fs::path dir = temp_dir("other");
  write_tiles(build_tiles(h, {}, p), dir);
  const TileSet set = read_tiles(dir);
  EXPECT_EQ(merge_tiles(set, h).level, h.level);
  EXPECT_THROW(merge_tiles(set, square_hierarchy(4096, 6)), InvalidInput);
  EXPECT_THROW(merge_tiles(set, square_hierarchy(4000, 5)), InvalidInput);
}

// index.json is fetched before the first stipple: one compact line per tile, floats in their
// shortest form that reads back as the same float, error bounds rounded up.
TEST(HierarchyTiles, IndexJsonIsCompactAndReadsBackExactly) {
  const PointHierarchy h = square_hierarchy(size_t{1} << 15, 7);
  TileParams p;
  p.root_points = 256;
  p.tile_points = 1024;
  const TileSetResult t = build_tiles(h, {}, p);
  const TileIndex back = parse_tile_index(t.index_json);
  EXPECT_EQ(size_t(std::count(t.index_json.begin(), t.index_json.end(), '\n')),
            t.index.tiles.size() + 2);
  EXPECT_LE(double(t.index_json.size()) / double(t.index.tiles.size()), 360.0);
  ASSERT_EQ(back.tiles.size(), t.index.tiles.size());
  for (size_t i = 0; i < back.tiles.size(); ++i) {
    const TileEntry &x = back.tiles[i], &y = t.index.tiles[i];
    EXPECT_EQ(x.bbox_min, y.bbox_min);
    EXPECT_EQ(x.bbox_max, y.bbox_max);
    EXPECT_EQ(x.radius_min, y.radius_min);
    EXPECT_EQ(x.radius_max, y.radius_max);
    EXPECT_EQ(x.position_error, y.position_error);
    EXPECT_EQ(x.radius_error, y.radius_error);
    EXPECT_GE(y.position_error, y.radius_min * p.position_error / 2);
  }
  EXPECT_EQ(back.root_points, 256);
  EXPECT_EQ(back.tile_points, 1024);
}

TEST(HierarchyTiles, ParamsOutOfRangeAreInvalidInput) {
  const TriangleMesh mesh = test::make_icosphere(1);
  const PointHierarchy h = test::make_test_hierarchy(mesh, 100, 1);
  TileParams p;
  p.tile_points = 0;
  EXPECT_THROW(build_tiles(h, {}, p), InvalidInput);
  p = {};
  p.position_error = 0;
  EXPECT_THROW(build_tiles(h, {}, p), InvalidInput);
}

}  // namespace
}  // namespace stipple
