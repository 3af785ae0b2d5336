// A unit icosphere (subdivision 4) built once by the whole pipeline into a temporary folder,
// with its hierarchy read back: the fixture of the refinement tests.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include "format/hierarchy_ply.h"
#include "mesh_generators.h"
#include "pipeline/pipeline.h"

namespace stipple::test {

struct BuiltSphere {
  std::filesystem::path dir;
  TriangleMesh mesh = make_icosphere(4);
  PointHierarchy points;
  // `tag` names the folder (one per test program and process); points and seed go to the build.
  BuiltSphere(const std::string& tag, int64_t points_wanted, uint64_t seed)
      : dir(std::filesystem::temp_directory_path() / (tag + "_" + std::to_string(getpid()))) {
    std::filesystem::create_directories(dir);
    write_obj(mesh, dir / "sphere.obj");
    JobOptions o;
    o.points = points_wanted;
    o.seed = seed;
    run_pipeline({dir / "sphere.obj", dir / "build", false}, o);
    points = read_hierarchy_ply(dir / "build" / "hierarchy.ply");
  }
  BuiltSphere(const BuiltSphere&) = delete;
  BuiltSphere& operator=(const BuiltSphere&) = delete;
  ~BuiltSphere() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

}  // namespace stipple::test
