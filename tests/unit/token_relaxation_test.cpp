#include "hierarchy/token_relaxation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "errors/errors.h"
#include "mesh/surface_mesh.h"
#include "mesh_generators.h"

namespace stipple {
namespace {

class TokenRelaxation : public ::testing::Test {
 protected:
  void SetUp() override {
    hierarchy_ = build_patch_hierarchy(make_surface_mesh(test::make_icosphere(4)));
  }
  const PatchLevel& graph() const { return hierarchy_.levels[0]; }

  // The `n` nodes nearest to `at`: a cluster of tokens far from relaxed.
  std::vector<uint32_t> cluster(size_t n, Vec3 at, size_t skip = 0) const {
    std::vector<uint32_t> nodes(graph().size());
    std::iota(nodes.begin(), nodes.end(), 0u);
    std::sort(nodes.begin(), nodes.end(), [&](uint32_t a, uint32_t b) {
      const double da = distance(graph().centre[a], at), db = distance(graph().centre[b], at);
      return da != db ? da < db : a < b;
    });
    return {nodes.begin() + long(skip), nodes.begin() + long(skip + n)};
  }

  static double min_distance(const PatchLevel& g, const std::vector<uint32_t>& tokens) {
    double m = 1e300;
    for (size_t i = 0; i < tokens.size(); ++i)
      for (size_t j = i + 1; j < tokens.size(); ++j)
        m = std::min(m, distance(g.centre[tokens[i]], g.centre[tokens[j]]));
    return m;
  }

  PatchHierarchy hierarchy_;
};

TEST_F(TokenRelaxation, ClusteredTokensSpreadAndEnergyDrops) {
  ThreadPool pool(2);
  const auto start = cluster(100, {0, 0, 1});
  TokenRelaxationParams p;
  p.rep_radius = 1.128 * std::sqrt(4 * M_PI / 100);
  const std::vector<uint8_t> blocked(graph().size(), 0);
  const TokenRelaxationResult r = relax_tokens(graph(), start, {}, blocked, p, pool);
  ASSERT_EQ(r.energy.size(), size_t(r.iterations) + 1);
  EXPECT_LE(r.iterations, 15);
  EXPECT_GT(r.moves, 0);
  EXPECT_LT(r.energy.back(), 0.6 * r.energy.front());
  EXPECT_GT(min_distance(graph(), r.token_node), 1.5 * min_distance(graph(), start));
}

TEST_F(TokenRelaxation, NeverSharesOrEntersBlockedNodes) {
  ThreadPool pool(2);
  const auto start = cluster(200, {1, 0, 0});
  // Block a ring of nodes around the cluster and place fixed points on them.
  std::vector<uint8_t> blocked(graph().size(), 0);
  std::vector<Vec3> fixed;
  for (uint32_t v : cluster(60, {1, 0, 0}, 200)) {
    blocked[v] = 1;
    fixed.push_back(graph().centre[v]);
  }
  TokenRelaxationParams p;
  p.rep_radius = 1.128 * std::sqrt(4 * M_PI / 260);
  const TokenRelaxationResult r = relax_tokens(graph(), start, fixed, blocked, p, pool);
  std::vector<uint32_t> sorted = r.token_node;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
  for (uint32_t v : r.token_node) EXPECT_FALSE(blocked[v]);
}

TEST_F(TokenRelaxation, FixedPointsPushTokensAway) {
  ThreadPool pool(1);
  const auto start = cluster(30, {0, 1, 0});
  // Fixed points on the cluster's own area, not blocking: tokens must leave them.
  std::vector<Vec3> fixed;
  for (uint32_t v : cluster(30, {0, 1, 0})) fixed.push_back(graph().centre[v] * 1.0);
  std::vector<uint8_t> blocked(graph().size(), 0);
  TokenRelaxationParams p;
  p.rep_radius = 0.4;
  const TokenRelaxationResult r = relax_tokens(graph(), start, fixed, blocked, p, pool);
  const Vec3 pole{0, 1, 0};
  double before = 0, after = 0;
  for (size_t i = 0; i < start.size(); ++i) {
    before += distance(graph().centre[start[i]], pole);
    after += distance(graph().centre[r.token_node[i]], pole);
  }
  EXPECT_GT(after, before * 1.5);
}

TEST_F(TokenRelaxation, IsIdenticalForAnyThreadCount) {
  const auto start = cluster(3000, {0, 0, -1});
  TokenRelaxationParams p;
  p.rep_radius = 1.128 * std::sqrt(4 * M_PI / 3000);
  const std::vector<uint8_t> blocked(graph().size(), 0);
  ThreadPool one(1), two(2), four(4);
  const auto a = relax_tokens(graph(), start, {}, blocked, p, one);
  const auto b = relax_tokens(graph(), start, {}, blocked, p, two);
  const auto c = relax_tokens(graph(), start, {}, blocked, p, four);
  EXPECT_EQ(a.token_node, b.token_node);
  EXPECT_EQ(a.token_node, c.token_node);
  EXPECT_EQ(a.energy, b.energy);
  EXPECT_EQ(a.energy, c.energy);
}

TEST_F(TokenRelaxation, RejectsABadRadiusOrNode) {
  ThreadPool pool(1);
  const std::vector<uint8_t> blocked(graph().size(), 0);
  EXPECT_THROW(relax_tokens(graph(), {0, 1}, {}, blocked, {}, pool), Internal);
  TokenRelaxationParams p;
  p.rep_radius = 0.1;
  EXPECT_THROW(relax_tokens(graph(), {uint32_t(graph().size())}, {}, blocked, p, pool), Internal);
}

}  // namespace
}  // namespace stipple
