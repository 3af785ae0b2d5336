// Finer levels on demand (hierarchy/refinement.h): fixed to the hierarchy, well spaced, the radius
// law continued, the same bytes for any region, capped.
#include "hierarchy/refinement.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <tuple>

#include "built_sphere.h"
#include "errors/errors.h"
#include "format/hierarchy_ply.h"
#include "hierarchy/spacing.h"
#include "mesh_generators.h"
#include "pipeline/pipeline.h"

namespace stipple {
namespace {

test::BuiltSphere& sphere() {
  static test::BuiltSphere s("stipple_refinement", 4000, 3);
  return s;
}

RefinementInput input(const RefinementSelector& wanted = {}) {
  RefinementInput in;
  in.hierarchy = &sphere().points;
  in.mesh = &sphere().mesh;
  in.seed = 3;
  in.wanted = wanted;
  return in;
}

// A point's bytes, for comparing results as sets.
std::set<std::vector<char>> as_set(const PointHierarchy& h) {
  std::set<std::vector<char>> out;
  for (size_t i = 0; i < h.size(); ++i) {
    std::vector<char> b(sizeof(float) * 9 + 8);
    char* p = b.data();
    std::memcpy(p, h.position[i].data(), 12);
    std::memcpy(p + 12, h.normal[i].data(), 12);
    std::memcpy(p + 24, &h.radius[i], 4);
    std::memcpy(p + 28, h.uv[i].data(), 8);
    std::memcpy(p + 36, &h.level[i], 4);
    std::memcpy(p + 40, &h.face[i], 4);
    out.insert(b);
  }
  return out;
}

TEST(Refinement, WholeSurfaceLevelsAreWellSpacedAndContinueTheRadiusLaw) {
  RefinementParams p;
  p.max_levels = 2;
  const RefinementResult r = build_refinement(input(), p);
  ASSERT_EQ(r.level_points.size(), 2u);
  const PointHierarchy all = append_refinement(sphere().points, r.points);
  const double area = test::surface_area(sphere().mesh);
  const SpacingReport s = measure_spacing(all.position, all.level, area, 1);
  const int64_t n0 = int64_t(sphere().points.size());
  std::vector<float> r0;  // the hierarchy's own density per radius (its finest level's median)
  for (size_t i = 0; i < size_t(n0); ++i)
    if (sphere().points.level[i] == 0) r0.push_back(sphere().points.radius[i]);
  std::nth_element(r0.begin(), r0.begin() + ptrdiff_t(r0.size() / 2), r0.end());
  const double rho0 = r0[r0.size() / 2];
  const double law0 = area / (0.8660254 * rho0 * rho0 * double(n0));
  for (int k = 1; k <= 2; ++k) {
    const PrefixSpacing& ps = s.prefixes[s.prefixes.size() - 3 + size_t(k)];
    ASSERT_EQ(ps.level, -k);
    const double ratio = double(ps.points) / double(n0);
    // The renderer's law: a point of radius rho stands for sqrt(3)/2 rho^2 of surface.
    const double law = area / (0.8660254 * r.level_radius[size_t(k - 1)] *
                               r.level_radius[size_t(k - 1)] * double(ps.points));
    std::printf(
        "level -%d: %lld points (x%.2f of the hierarchy), p1 %.3f cv %.3f, law %.3f "
        "(hierarchy %.3f)\n",
        k, (long long)ps.points, ratio, ps.p1, ps.cv, law, law0);
    EXPECT_NEAR(ratio, std::pow(4.0, k), 0.1 * std::pow(4.0, k));
    EXPECT_NEAR(law / law0, 1.0, 0.05);  // the hierarchy's density per radius, continued
    EXPECT_GT(ps.p1, 0.55);
    EXPECT_LT(ps.cv, 0.25);
  }
}

TEST(Refinement, TheHierarchyIsUntouchedAndTheOrderGuaranteeHolds) {
  RefinementParams p;
  p.max_levels = 2;
  const RefinementResult r = build_refinement(input(), p);
  const PointHierarchy all = append_refinement(sphere().points, r.points);
  const PointHierarchy& h = sphere().points;
  ASSERT_GT(all.size(), h.size());
  for (size_t i = 0; i < h.size(); ++i) {
    ASSERT_EQ(all.position[i], h.position[i]);
    ASSERT_EQ(all.radius[i], h.radius[i]);
  }
  for (size_t i = 1; i < all.size(); ++i) {
    ASSERT_LE(all.radius[i], all.radius[i - 1]) << i;
    ASSERT_LE(all.level[i], all.level[i - 1]) << i;
  }
}

TEST(Refinement, APointHasTheSameBytesWhateverRegionAskedForIt) {
  auto cap = [](double cos_min, int max_level) {
    return [=](const RefinementCell& c) {
      if (c.level > max_level) return false;
      // Wanted when the box comes near the cap around +z of angular radius acos(cos_min).
      const double z = c.hi[2];
      return z >= cos_min - (c.hi[0] - c.lo[0]);
    };
  };
  RefinementParams p;
  p.max_levels = 3;
  const RefinementResult small = build_refinement(input(cap(0.95, 3)), p);
  const RefinementResult large = build_refinement(input(cap(0.7, 3)), p);
  const RefinementResult again = build_refinement(input(cap(0.95, 3)), p);
  ASSERT_GT(small.points.size(), 100u);
  ASSERT_GT(large.points.size(), small.points.size());
  EXPECT_EQ(as_set(small.points), as_set(again.points));
  EXPECT_EQ(small.points.position, again.points.position);
  const auto a = as_set(small.points), b = as_set(large.points);
  EXPECT_TRUE(std::includes(b.begin(), b.end(), a.begin(), a.end()));
}

TEST(Refinement, TheCapLeavesOutWholeLevels) {
  RefinementParams p;
  p.max_levels = 3;
  p.max_points = 20000;  // level 1 (~12K) fits, level 2 (~48K more) does not
  const RefinementResult r = build_refinement(input(), p);
  EXPECT_TRUE(r.capped);
  EXPECT_EQ(r.level_points.size(), 1u);
  EXPECT_LE(int64_t(r.points.size()), p.max_points);
  for (int32_t l : r.points.level) EXPECT_EQ(l, -1);
}

TEST(Refinement, NothingWantedGivesNothing) {
  const RefinementResult r = build_refinement(input([](const RefinementCell&) { return false; }));
  EXPECT_EQ(r.points.size(), 0u);
  EXPECT_FALSE(r.capped);
}

TEST(Refinement, EmptyInputIsRefused) {
  RefinementInput in = input();
  PointHierarchy empty;
  in.hierarchy = &empty;
  EXPECT_THROW(build_refinement(in), InvalidInput);
  in = input();
  TriangleMesh none;
  in.mesh = &none;
  EXPECT_THROW(build_refinement(in), InvalidInput);
}

}  // namespace
}  // namespace stipple
