// stipple_stage_bench: one Google Benchmark per engine stage on a generated torus (the pipeline's
// order: load -> subdivide -> patch hierarchy -> relaxation -> output), plus the two baselines, so
// a change's effect on each stage shows. Each stage's input is built once, outside the timing.
//   build/tests/bench/stipple_stage_bench [--benchmark_filter=...] [--benchmark_min_time=...]
// STIPPLE_BENCH_MESH=FILE and STIPPLE_BENCH_POINTS=N replace the torus and the 20,000 points (e.g.
// the 1.5M-face horse at 10M points for the subdivision and fusion stages); the point hierarchy
// is built only for the stages that need it.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <unistd.h>

#include "baseline/simplification_hierarchy.h"
#include "baseline/uniform_sampling.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"
#include "hierarchy/patch_fusion.h"
#include "hierarchy/point_hierarchy.h"
#include "hierarchy/spacing.h"
#include "mesh/mesh_loader.h"
#include "mesh/subdivision.h"
#include "mesh_generators.h"

namespace {

using namespace stipple;

// The generated input (a 48,000-face torus) and 20,000 points: large enough for every stage to
// take milliseconds, small enough that the whole target runs in well under a minute.
constexpr int kNu = 200, kNv = 120;
constexpr int64_t kPoints = 20000;

struct Inputs {
  std::filesystem::path dir;
  std::filesystem::path mesh_file;
  LoadResult loaded;
  SubdivisionParams sub_params;
  SubdivisionResult sub;
  PatchHierarchy patches;
  int64_t target_points = kPoints;
  PointHierarchyResult points;
  bool points_built = false;
  HierarchyInfo info;

  Inputs() {
    dir = std::filesystem::temp_directory_path() /
          ("stipple_stage_bench_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    mesh_file = dir / "torus.ply";
    if (const char* m = std::getenv("STIPPLE_BENCH_MESH")) {
      mesh_file = m;
    } else {
      test::write_ply_binary(test::make_torus(1.0, 0.35, kNu, kNv), mesh_file);
    }
    if (const char* n = std::getenv("STIPPLE_BENCH_POINTS")) target_points = std::atoll(n);
    loaded = load_mesh(mesh_file);
    sub_params.max_face_area = target_face_area(loaded.stats.surface_area, target_points);
    sub = subdivide(loaded.mesh, sub_params);
    patches = build_patch_hierarchy(sub.mesh, {});
    info.surface_area = loaded.stats.surface_area;
    info.bbox_min = loaded.stats.bbox_min;
    info.bbox_max = loaded.stats.bbox_max;
  }
  ~Inputs() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

Inputs& inputs() {
  static Inputs in;
  return in;
}

// The inputs with their point hierarchy (built on first use).
Inputs& inputs_with_points() {
  Inputs& in = inputs();
  if (!in.points_built) {
    PointHierarchyParams hp;
    hp.target_points = in.target_points;
    in.points = build_point_hierarchy(in.sub.mesh, in.patches, in.loaded.mesh, hp);
    in.points_built = true;
  }
  return in;
}

void BM_Load(benchmark::State& state) {
  Inputs& in = inputs();
  for (auto _ : state) benchmark::DoNotOptimize(load_mesh(in.mesh_file));
  state.counters["faces"] = double(in.loaded.mesh.triangles.size());
}

void BM_Subdivide(benchmark::State& state) {
  Inputs& in = inputs();
  SubdivisionParams sp = in.sub_params;
  sp.threads = int(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(subdivide(in.loaded.mesh, sp));
  state.counters["faces_out"] = double(in.sub.faces_out);
}

void BM_PatchHierarchy(benchmark::State& state) {
  Inputs& in = inputs();
  PatchHierarchyParams pp;
  pp.threads = int(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(build_patch_hierarchy(in.sub.mesh, pp));
  state.counters["levels"] = double(in.patches.levels.size());
}

void BM_Relaxation(benchmark::State& state) {
  Inputs& in = inputs_with_points();
  PointHierarchyParams hp;
  hp.target_points = in.target_points;
  hp.threads = int(state.range(0));
  for (auto _ : state)
    benchmark::DoNotOptimize(build_point_hierarchy(in.sub.mesh, in.patches, in.loaded.mesh, hp));
  state.counters["points"] = double(in.points.points.size());
  state.counters["points_per_s"] = benchmark::Counter(
      double(in.points.points.size()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_OutputPly(benchmark::State& state) {
  Inputs& in = inputs_with_points();
  const auto path = in.dir / "hierarchy.ply";
  for (auto _ : state) write_hierarchy_ply(in.points.points, in.info, path);
}

void BM_OutputDraco(benchmark::State& state) {
  Inputs& in = inputs_with_points();
  for (auto _ : state) {
    benchmark::DoNotOptimize(encode_hierarchy_drc(in.points.points, in.info));
    benchmark::DoNotOptimize(encode_mesh_drc(in.loaded.mesh));
  }
}

void BM_Spacing(benchmark::State& state) {
  Inputs& in = inputs_with_points();
  for (auto _ : state)
    benchmark::DoNotOptimize(measure_spacing(in.points.points.position, in.points.points.level,
                                             in.loaded.stats.surface_area));
}

void BM_BaselineSimplification(benchmark::State& state) {
  Inputs& in = inputs();
  SimplificationParams p;
  p.target_points = kPoints;
  for (auto _ : state) benchmark::DoNotOptimize(build_simplification_hierarchy(in.loaded.mesh, p));
}

void BM_BaselineUniform(benchmark::State& state) {
  Inputs& in = inputs();
  UniformSamplingParams p;
  p.points = kPoints;
  for (auto _ : state) benchmark::DoNotOptimize(build_uniform_sampling(in.loaded.mesh, p));
}

BENCHMARK(BM_Load)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Subdivide)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PatchHierarchy)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Relaxation)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OutputPly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OutputDraco)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Spacing)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineSimplification)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaselineUniform)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
