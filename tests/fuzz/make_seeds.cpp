// Writes the seed corpora of the fuzz targets: small files of every kind the tests write
// (generated meshes in each format and variant, hierarchy files, options, upload requests).
// Usage: fuzz_seeds DIR   (DIR/<target>/<name> for each target of tests/fuzz/run)
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "../unit/format_test_util.h"
#include "colour_assets.h"
#include "format/hierarchy_draco.h"
#include "format/hierarchy_ply.h"
#include "format/hierarchy_tiles.h"
#include "gltf_draco_doc.h"
#include "gltf_test_scenes.h"
#include "mesh_generators.h"

namespace fs = std::filesystem;
using namespace stipple;

namespace {

void put(const fs::path& dir, const std::string& name, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

template <typename T>
void append(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}

void mesh_seeds(const fs::path& root) {
  const TriangleMesh ico = test::make_icosahedron();
  const TriangleMesh grid = test::make_grid(1.0, 2);
  test::write_obj(ico, root / "fuzz_mesh_obj" / "ico.obj");
  test::write_obj(grid, root / "fuzz_mesh_obj" / "grid.obj");
  put(root / "fuzz_mesh_obj", "quads.obj",
      "# quads and a pentagon\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nvt 0 0\nvn 0 0 1\n"
      "f 1/1/1 2/1/1 3/1/1 4/1/1\nf -4 -3 -1\nf 2 5 3 4 1\n");
  // Every space character OpenMesh splits a keyword at (CI's fuzz run found "f\f" unchecked).
  put(root / "fuzz_mesh_obj", "spaces.obj",
      "v 0 0 0\nv\f1 0 0\n\rv 0 1 0\r\nvt 0 0\nvn 0 0 1\nf\f1/1/1\v2//1\t3/1\n\ff 1 2 3\n");
  test::write_ply_ascii(ico, root / "fuzz_mesh_ply" / "ascii.ply");
  test::write_ply_binary(ico, root / "fuzz_mesh_ply" / "binary.ply");
  put(root / "fuzz_mesh_ply", "strips.ply",
      "ply\nformat ascii 1.0\ncomment tristrips\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nelement tristrips 1\n"
      "property list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 1\n"
      "7 0 1 2 3 -1 3 2\n");
  put(root / "fuzz_mesh_ply", "variant.ply",
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
      "property double z\nproperty list uchar float uv\nelement face 2\nproperty uchar red\n"
      "property list uint uint vertex_index\nend_header\n0 0 0 0\n1 0 0 2 0 1\n0 1 0 0\n"
      "1 1 1 0\n7 3 0 1 2\n9 4 1 3 2 0\n");
  test::write_stl_ascii(ico, root / "fuzz_mesh_stl" / "ascii.stl");
  test::write_stl_binary(ico, root / "fuzz_mesh_stl" / "binary.stl");
  test::write_off(ico, root / "fuzz_mesh_off" / "ico.off");
  std::string off = "OFF BINARY\n";
  for (uint32_t v : {4u, 2u, 0u}) append(off, v);
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 1.f}) append(off, v);
  for (uint32_t v : {3u, 0u, 1u, 2u, 4u, 0u, 1u, 2u, 3u}) append(off, v);
  put(root / "fuzz_mesh_off", "binary.off", off);
  put(root / "fuzz_mesh_off", "colors.off",
      "COFF\n# a comment\n4 1 0\n0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n0 1 1 9 9 9\n"
      "4 0 1 2 3 1 2 3\n");
}

void hierarchy_seeds(const fs::path& root) {
  const TriangleMesh sphere = test::make_icosphere(1);
  const PointHierarchy h = test::make_test_hierarchy(sphere, 24, 7, 3);
  const HierarchyInfo info = test::make_test_info(h, sphere);
  write_hierarchy_ply(h, info, root / "fuzz_hierarchy_ply" / "hierarchy.ply");
  write_hierarchy_ply(h, root / "fuzz_hierarchy_ply" / "bare.ply");
  write_hierarchy_drc(h, info, root / "fuzz_hierarchy_draco" / "hierarchy.drc");
  write_mesh_drc(sphere, root / "fuzz_hierarchy_draco" / "mesh.drc");
  // Tiles (issue 13): small root and tile sizes so a few tiles and their index come out.
  TileParams tp;
  tp.root_points = 6;
  tp.tile_points = 5;
  write_tiles(build_tiles(h, info, tp), root / "fuzz_hierarchy_tiles");
}

void request_seeds(const fs::path& root) {
  const fs::path u = root / "fuzz_upload_checks";
  const std::string nul(1, '\0');
  put(u, "ply", "ply" + nul + "model/ply" + nul + "m.ply" + nul + "ply\nformat ascii 1.0\n");
  put(u, "obj", nul + "text/plain" + nul + "m.obj" + nul + "v 0 0 0\nf 1 1 1\n");
  put(u, "off", nul + nul + "m.off" + nul + "OFF\n3 1 0\n");
  std::string stl = "stl" + nul + "model/stl" + nul + nul + std::string(80, ' ');
  append(stl, uint32_t(1));
  stl += std::string(50, '\0');
  put(u, "stl", stl);
  const fs::path o = root / "fuzz_job_options";
  put(o, "full", R"({"points":1000,"seed":7,"threads":2,"method":"graph","lossless":false})");
  put(o, "simplification", R"({"method":"simplification","lossless":true})");
  put(o, "empty", "{}");
  put(o, "bad", R"({"points":-1,"extra":[1,2,{"a":null}]})");
}

// Each test scene as a .glb and as a .gltf (base64 buffer); fuzz_gltf reads both from bytes.
void gltf_seeds(const fs::path& root) {
  const fs::path g = root / "fuzz_gltf";
  const std::pair<const char*, test::GltfDoc> scenes[] = {
      {"cylinder", test::make_bending_cylinder()},
      {"heartbeat", test::make_heartbeat()},
      {"three", test::make_static_three()},
      {"keyed", test::make_keyed_triangle()},
      {"strip_fan", test::make_strip_and_fan()}};
  for (const auto& [name, doc] : scenes) {
    const std::vector<uint8_t> glb = doc.to_glb();
    put(g, std::string(name) + ".glb", std::string(glb.begin(), glb.end()));
    put(g, std::string(name) + ".gltf", doc.to_gltf());
  }
  // KHR_draco_mesh_compression (issue 10): edgebreaker and sequential payloads (three and keyed
  // are small enough for the default -max_len of 16 KiB).
  test::DracoDocParams sequential;
  sequential.sequential = true;
  const std::pair<const char*, test::GltfDoc> draco[] = {
      {"draco_three", test::draco_compressed(test::make_static_three())},
      {"draco_keyed", test::draco_compressed(test::make_keyed_triangle(), sequential)},
      {"draco_cylinder", test::draco_compressed(test::make_bending_cylinder())},
      {"draco_heartbeat", test::draco_compressed(test::make_heartbeat(), sequential)}};
  for (const auto& [name, doc] : draco) {
    const std::vector<uint8_t> glb = doc.to_glb();
    put(g, std::string(name) + ".glb", std::string(glb.begin(), glb.end()));
  }
}

void obj_group_seeds(const fs::path& root) {
  const fs::path o = root / "fuzz_obj_groups";
  put(o, "groups.obj",
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nf 1 2 3\no first\nf 2 4 3\n"
      "g  second part \nf 1 2 5\no first\nf 1 3 5 2\ng empty\n");
  test::write_obj(test::make_icosahedron(), o / "ico.obj");
}

// fuzz_colour: byte 0 even, an image for the texture decoder; odd, the MTL of a fixed textured OBJ.
void colour_seeds(const fs::path& root) {
  const fs::path c = root / "fuzz_colour";
  const std::vector<uint8_t> px =
      test::make_pixels(8, 8, [](int x, int y) { return (x + y) % 2 ? 0xffffffu : 0u; });
  put(c, "png", std::string(1, '\0') + test::encode_png(8, 8, px));
  put(c, "jpeg", std::string(1, '\2') + test::encode_jpeg(8, 8, px));
  put(c, "kd.mtl", "\1# diffuse only\nnewmtl a\nKd 0.5 0.2 0.1\n");
  put(c, "map.mtl", "\1newmtl a\nKd 1 1 1\nmap_Kd -s 1 1 1 missing.png\nnewmtl b\nKd 0 0 0\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds DIR\n");
    return 2;
  }
  const fs::path root = argv[1];
  for (const char* d :
       {"fuzz_mesh_obj", "fuzz_mesh_ply", "fuzz_mesh_stl", "fuzz_mesh_off", "fuzz_hierarchy_ply",
        "fuzz_hierarchy_draco", "fuzz_gltf", "fuzz_obj_groups", "fuzz_colour",
        "fuzz_hierarchy_tiles"})
    fs::create_directories(root / d);
  mesh_seeds(root);
  hierarchy_seeds(root);
  request_seeds(root);
  gltf_seeds(root);
  obj_group_seeds(root);
  colour_seeds(root);
  return 0;
}
