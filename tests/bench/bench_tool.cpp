// stipple_bench_tool: the benchmark's helpers that are not part of the product.
//   uniform MESH -o OUT.ply [--points N] [--seed S]         uniform random points (the floor)
//   simplification MESH -o OUT.ply [--points N] [--seed S]  the RTA baseline without the pipeline
//   loop MESH -o OUT.ply [--steps K]                        OpenMesh Loop subdivision, binary PLY
//   convert MESH -o OUT.ply                                 the loaded mesh as binary PLY (for
//                                                           tools whose readers choke on an OBJ)
//   torus -o OUT.ply [--nu U] [--nv V]                      the generated benchmark mesh
// Each writes OUT and prints one JSON line of counts; errors are one line on stderr, exit 2.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>
#include <nlohmann/json.hpp>

#include "baseline/simplification_hierarchy.h"
#include "baseline/uniform_sampling.h"
#include "errors/errors.h"
#include "format/hierarchy_ply.h"
#include "mesh/mesh_loader.h"
#include "mesh_generators.h"

namespace {

using namespace stipple;

struct Options {
  std::vector<std::string> positional;
  std::string output;
  int64_t points = 100000;
  uint64_t seed = 1;
  int steps = 2;
  int nu = 300, nv = 150;
};

int64_t parse_int(const std::string& name, const std::string& v) {
  char* end = nullptr;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || x < 0) throw InvalidInput(name + ": bad number '" + v + "'");
  return x;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw InvalidInput(a + " needs a value");
      return argv[++i];
    };
    if (a == "-o")
      o.output = value();
    else if (a == "--points")
      o.points = parse_int(a, value());
    else if (a == "--seed")
      o.seed = uint64_t(parse_int(a, value()));
    else if (a == "--steps")
      o.steps = int(parse_int(a, value()));
    else if (a == "--nu")
      o.nu = int(parse_int(a, value()));
    else if (a == "--nv")
      o.nv = int(parse_int(a, value()));
    else if (!a.empty() && a[0] == '-')
      throw InvalidInput("unknown option " + a);
    else
      o.positional.push_back(a);
  }
  if (o.output.empty()) throw InvalidInput("-o OUT is required");
  return o;
}

const std::string& the_mesh(const Options& o) {
  if (o.positional.size() != 1) throw InvalidInput("exactly one MESH argument expected");
  return o.positional[0];
}

TriangleMesh loop_subdivide(const TriangleMesh& in, int steps) {
  using Mesh = OpenMesh::TriMesh_ArrayKernelT<>;
  Mesh mesh;
  std::vector<Mesh::VertexHandle> vh;
  vh.reserve(in.positions.size());
  for (const auto& p : in.positions) vh.push_back(mesh.add_vertex(Mesh::Point(p[0], p[1], p[2])));
  for (const auto& t : in.triangles) mesh.add_face(vh[t[0]], vh[t[1]], vh[t[2]]);
  OpenMesh::Subdivider::Uniform::LoopT<Mesh> loop;
  loop.attach(mesh);
  loop(size_t(steps));
  loop.detach();
  mesh.garbage_collection();
  TriangleMesh out;
  out.positions.reserve(mesh.n_vertices());
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    out.positions.push_back({p[0], p[1], p[2]});
  }
  out.triangles.reserve(mesh.n_faces());
  for (auto f : mesh.faces()) {
    std::array<uint32_t, 3> tri{};
    int k = 0;
    for (auto v : mesh.fv_range(f)) tri[size_t(k++)] = uint32_t(v.idx());
    out.triangles.push_back(tri);
  }
  return out;
}

int run(int argc, char** argv) {
  if (argc < 2)
    throw InvalidInput("usage: stipple_bench_tool uniform|simplification|loop|convert|torus ...");
  const std::string cmd = argv[1];
  const Options o = parse(argc, argv);
  nlohmann::json j;
  if (cmd == "uniform" || cmd == "simplification") {
    const LoadResult loaded = load_mesh(the_mesh(o));
    PointHierarchy h;
    if (cmd == "uniform") {
      UniformSamplingParams p;
      p.points = o.points;
      p.seed = o.seed;
      h = build_uniform_sampling(loaded.mesh, p);
    } else {
      SimplificationParams p;
      p.target_points = o.points;
      p.seed = o.seed;
      SimplificationResult r = build_simplification_hierarchy(loaded.mesh, p);
      j["collapses"] = r.collapses;
      j["subdivision_rounds"] = r.subdivision_rounds;
      j["working_vertices"] = r.working_vertices;
      h = std::move(r.points);
    }
    write_hierarchy_ply(h, o.output);
    j["points"] = h.size();
  } else if (cmd == "loop" || cmd == "convert") {
    const LoadResult loaded = load_mesh(the_mesh(o));
    const TriangleMesh m = cmd == "loop" ? loop_subdivide(loaded.mesh, o.steps) : loaded.mesh;
    test::write_ply_binary(m, o.output);
    j["vertices"] = m.positions.size();
    j["faces"] = m.triangles.size();
  } else if (cmd == "torus") {
    const TriangleMesh m = test::make_torus(1.0, 0.35, o.nu, o.nv);
    test::write_ply_binary(m, o.output);
    j["vertices"] = m.positions.size();
    j["faces"] = m.triangles.size();
  } else {
    throw InvalidInput("unknown command '" + cmd + "'");
  }
  std::printf("%s\n", j.dump().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    const int status = stipple::exit_status(e);
    std::fprintf(stderr, "stipple_bench_tool: %s%s\n", status == 1 ? "internal error: " : "",
                 e.what());
    return status;
  }
}
