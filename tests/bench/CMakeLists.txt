# Benchmarks (not part of CI): the per-stage Google Benchmark target and the helper tool that
# tests/bench/run uses for the baselines and the generated meshes.
find_package(benchmark REQUIRED)

add_executable(stipple_stage_bench stage_bench.cpp)
target_link_libraries(stipple_stage_bench PRIVATE stipple_baseline stipple_format
                      stipple_test_support benchmark::benchmark)
stipple_target_defaults(stipple_stage_bench)

add_executable(stipple_bench_tool bench_tool.cpp)
target_link_libraries(stipple_bench_tool PRIVATE stipple_baseline stipple_format
                      stipple_test_support OpenMeshCore OpenMeshTools)
stipple_target_defaults(stipple_bench_tool)
