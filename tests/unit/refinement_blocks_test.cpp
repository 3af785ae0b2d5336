// Refinement blocks (hierarchy/refinement_blocks.h): a block holds exactly the level-k points the
// whole-surface refinement has in its box; addresses parse strictly and are range checked; the
// level-1 blocks listed by the grid cover every level-1 point.
#include "hierarchy/refinement_blocks.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <set>
#include <tuple>

#include "built_sphere.h"
#include "errors/errors.h"
#include "format/hierarchy_ply.h"
#include "mesh_generators.h"
#include "pipeline/pipeline.h"

namespace stipple {
namespace {

test::BuiltSphere& sphere() {
  static test::BuiltSphere s("stipple_blocks", 3000, 5);
  return s;
}

RefinementInput input() {
  RefinementInput in;
  in.hierarchy = &sphere().points;
  in.mesh = &sphere().mesh;
  in.seed = 5;
  return in;
}

using Key = std::tuple<float, float, float, float, int>;
std::set<Key> keys(const PointHierarchy& h, int level) {
  std::set<Key> out;
  for (size_t i = 0; i < h.size(); ++i)
    if (h.level[i] == level)
      out.insert({h.position[i][0], h.position[i][1], h.position[i][2], h.radius[i], h.face[i]});
  return out;
}

bool in_box(const std::array<float, 3>& p, const std::array<double, 3>& lo,
            const std::array<double, 3>& hi) {
  for (size_t a = 0; a < 3; ++a)
    if (p[a] < lo[a] || p[a] >= hi[a]) return false;
  return true;
}

TEST(RefinementBlocks, BlockHoldsExactlyTheWholeRefinementsPointsInItsBox) {
  RefinementParams params;
  params.max_levels = 2;
  const RefinementResult whole = build_refinement(input(), params);
  const RefinementGrid grid = refinement_grid(sphere().points, sphere().mesh);
  ASSERT_GE(grid.max_levels, 2);
  ASSERT_GT(block_depth(grid, 2), 0);  // level 2 is cut into several blocks
  for (int level = 1; level <= 2; ++level) {
    const int64_t n = int64_t(1) << block_depth(grid, level);
    std::set<Key> merged;
    int64_t blocks = 0;
    for (int64_t x = 0; x < n; ++x)
      for (int64_t y = 0; y < n; ++y)
        for (int64_t z = 0; z < n; ++z) {
          const RefinementBlock b{level, x, y, z};
          const RefinementBlockResult r = build_refinement_block(input(), b);
          ASSERT_FALSE(r.capped);
          std::array<double, 3> lo{}, hi{};
          block_box(grid, b, lo, hi);
          for (size_t i = 0; i < r.points.size(); ++i) {
            EXPECT_EQ(r.points.level[i], -level);
            EXPECT_TRUE(in_box(r.points.position[i], lo, hi)) << block_id(b);
            if (i > 0) {
              EXPECT_LE(r.points.radius[i], r.points.radius[i - 1]);
            }
          }
          const std::set<Key> mine = keys(r.points, -level);
          EXPECT_EQ(mine.size(), r.points.size());
          blocks += mine.empty() ? 0 : 1;
          merged.insert(mine.begin(), mine.end());
        }
    if (block_depth(grid, level) > 0) {
      EXPECT_GT(blocks, 1) << "level " << level;
    }
    EXPECT_EQ(merged, keys(whole.points, -level)) << "level " << level;
  }
}

TEST(RefinementBlocks, LevelOneBlocksCoverEveryLevelOnePoint) {
  RefinementParams params;
  params.max_levels = 1;
  const RefinementResult whole = build_refinement(input(), params);
  const RefinementGrid grid = refinement_grid(sphere().points, sphere().mesh);
  ASSERT_FALSE(grid.level1_blocks.empty());
  int64_t total = 0;
  for (const auto& c : grid.level1_blocks)
    total += int64_t(build_refinement_block(input(), {1, c[0], c[1], c[2]}).points.size());
  EXPECT_EQ(total, int64_t(whole.points.size()));
  EXPECT_EQ(grid.level_radius.size(), size_t(grid.max_levels));
  EXPECT_NEAR(grid.level_radius[0], whole.level_radius[0], 1e-12);
}

TEST(RefinementBlocks, IdsParseStrictlyAndRoundTrip) {
  RefinementBlock b;
  ASSERT_TRUE(parse_block_id("3-7-0-12", b));
  EXPECT_EQ(b.level, 3);
  EXPECT_EQ(b.x, 7);
  EXPECT_EQ(b.z, 12);
  EXPECT_EQ(block_id(b), "3-7-0-12");
  for (const char* bad : {"", "3", "3-7-0", "3-7-0-12-1", "0-0-0-0", "-1-0-0-0", "3-07-0-0",
                          "3-+7-0-0", "3-7-0-0x", "65-0-0-0", "3-7--0", "3-1234567890-0-0"})
    EXPECT_FALSE(parse_block_id(bad, b)) << bad;
}

TEST(RefinementBlocks, OutOfRangeBlocksAreRefusedWithTheirProblem) {
  const RefinementGrid grid = refinement_grid(sphere().points, sphere().mesh);
  const int64_t n = int64_t(1) << block_depth(grid, 1);
  EXPECT_EQ(block_problem(grid, {1, n - 1, 0, 0}), "");
  EXPECT_NE(block_problem(grid, {1, n, 0, 0}).find("outside the grid"), std::string::npos);
  EXPECT_NE(block_problem(grid, {grid.max_levels + 1, 0, 0, 0}).find("level"), std::string::npos);
  EXPECT_THROW(build_refinement_block(input(), {1, 0, n, 0}), InvalidInput);
}

TEST(RefinementBlocks, CapStopsABlockWithoutPartialPoints) {
  const RefinementGrid grid = refinement_grid(sphere().points, sphere().mesh);
  const auto& c = grid.level1_blocks.front();
  RefinementParams params;
  params.max_points = 10;
  const RefinementBlockResult r = build_refinement_block(input(), {1, c[0], c[1], c[2]}, params);
  EXPECT_TRUE(r.capped);
  EXPECT_EQ(r.points.size(), 0u);
}

}  // namespace
}  // namespace stipple
