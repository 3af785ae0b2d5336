#include "mesh/mesh_loader.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "errors/errors.h"
#include "mesh_generators.h"
#include "mesh_test_util.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;
using test::append_floats;
using test::contains;
using test::invalid_message;
using test::read_all;
using MeshLoader = test::MeshFileTest;

std::string ply_header(const char* format, uint64_t vertices, uint64_t faces) {
  return std::string("ply\nformat ") + format + " 1.0\nelement vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
         std::to_string(faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
}

void append_binary_face(std::string& s, int32_t a, int32_t b, int32_t c) {
  s.push_back(char(3));
  for (int32_t i : {a, b, c}) s.append(reinterpret_cast<const char*>(&i), 4);
}

void expect_same_surface(const LoadResult& r, const TriangleMesh& m) {
  EXPECT_EQ(r.stats.triangles, int64_t(m.triangles.size()));
  EXPECT_EQ(r.mesh.triangles.size(), m.triangles.size());
  const double area = test::surface_area(m);
  EXPECT_NEAR(r.stats.surface_area, area, 1e-6 * area);
  EXPECT_NEAR(test::surface_area(r.mesh), area, 1e-6 * area);
  EXPECT_EQ(r.stats.faces_repaired, 0);
  EXPECT_EQ(r.stats.degenerate_dropped, 0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.stats.bbox_min[i], -1.0, 1e-6);
    EXPECT_NEAR(r.stats.bbox_max[i], 1.0, 1e-6);
  }
}

TEST_F(MeshLoader, LoadsEveryFormatWithTheRightCounts) {
  const TriangleMesh sphere = test::make_icosphere(2);  // 320 faces, 162 vertices
  struct Case {
    const char* name;
    void (*writer)(const TriangleMesh&, const fs::path&);
  } cases[] = {{"m.obj", test::write_obj},           {"m.off", test::write_off},
               {"ascii.ply", test::write_ply_ascii}, {"binary.ply", test::write_ply_binary},
               {"ascii.stl", test::write_stl_ascii}, {"binary.stl", test::write_stl_binary}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    c.writer(sphere, file(c.name));
    LoadResult r = load_mesh(file(c.name));
    EXPECT_EQ(r.stats.faces_read, 320);
    EXPECT_EQ(r.stats.polygons_triangulated, 0);
    // STL stores corners per triangle; OpenMesh merges equal ones back into 162 vertices.
    EXPECT_EQ(r.stats.vertices, 162);
    EXPECT_EQ(r.mesh.positions.size(), 162u);
    expect_same_surface(r, sphere);
  }
}

TEST_F(MeshLoader, KeepsTrianglesAndVerticesInFileOrder) {
  const TriangleMesh sphere = test::make_icosphere(1);
  test::write_ply_binary(sphere, file("m.ply"));
  LoadResult r = load_mesh(file("m.ply"));
  EXPECT_EQ(r.mesh.triangles, sphere.triangles);
  EXPECT_EQ(r.mesh.positions, sphere.positions);
}

TEST_F(MeshLoader, ExtensionIsCaseInsensitive) {
  test::write_obj(test::make_icosahedron(), file("UPPER.OBJ"));
  EXPECT_EQ(load_mesh(file("UPPER.OBJ")).stats.triangles, 20);
}

TEST_F(MeshLoader, TriangulatesQuadsAndCountsThem) {
  // A 2 x 2 grid of quads plus one pentagon (a regular-ish fan), all convex.
  std::string obj =
      "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\nv 0 2 0\nv 1 2 0\nv 2 2 0\n"
      "f 1 2 5 4\nf 2 3 6 5\nf 4 5 8 7\nf 5 6 9 8\n"
      "v 3 0 0\nv 4 0 0\nv 4.5 1 0\nv 3.5 2 0\nv 2.5 1 0\nf 10 11 12 13 14\n";
  LoadResult r = load_mesh(write("quads.obj", obj));
  EXPECT_EQ(r.stats.faces_read, 5);
  EXPECT_EQ(r.stats.polygons_triangulated, 5);
  EXPECT_EQ(r.stats.triangles, 4 * 2 + 3);
  EXPECT_NEAR(r.stats.surface_area, 4.0 + 2.5, 1e-6);  // four unit quads and the pentagon
}

TEST_F(MeshLoader, RejectsMissingFile) {
  std::string m = invalid_message(file("nothere.obj"));
  EXPECT_TRUE(contains(m, "does not exist")) << m;
}

TEST_F(MeshLoader, RejectsADirectory) {
  fs::create_directories(file("folder.obj"));
  std::string m = invalid_message(file("folder.obj"));
  EXPECT_TRUE(contains(m, "not a regular file")) << m;
}

TEST_F(MeshLoader, RejectsEmptyFile) {
  for (const char* name : {"e.obj", "e.ply", "e.stl", "e.off"}) {
    std::string m = invalid_message(write(name, ""));
    EXPECT_TRUE(contains(m, "is empty")) << m;
  }
}

TEST_F(MeshLoader, RejectsRandomBytes) {
  std::mt19937 rng(12345);
  for (const char* name : {"r.obj", "r.ply", "r.stl", "r.off"}) {
    std::string bytes(4096, '\0');
    for (char& c : bytes) c = char(rng() & 0xff);
    invalid_message(write(name, bytes));
  }
}

TEST_F(MeshLoader, RejectsTruncatedPly) {
  const TriangleMesh sphere = test::make_icosphere(2);
  test::write_ply_binary(sphere, file("full.ply"));
  test::write_ply_ascii(sphere, file("full_ascii.ply"));
  for (const char* src : {"full.ply", "full_ascii.ply"}) {
    const std::string bytes = read_all(file(src));
    for (double keep : {0.3, 0.7, 0.95}) {
      SCOPED_TRACE(std::string(src) + " " + std::to_string(keep));
      invalid_message(write("cut.ply", bytes.substr(0, size_t(double(bytes.size()) * keep))));
    }
  }
}

TEST_F(MeshLoader, RejectsHugeDeclaredFaceCount) {
  // 2^31 faces declared, ten present: refused from the header, before any parsing.
  std::string ply = ply_header("binary_little_endian", 3, uint64_t(1) << 31);
  append_floats(ply, {0, 0, 0, 1, 0, 0, 0, 1, 0});
  for (int i = 0; i < 10; ++i) append_binary_face(ply, 0, 1, 2);
  const auto start = std::chrono::steady_clock::now();
  std::string m = invalid_message(write("huge.ply", ply));
  EXPECT_TRUE(contains(m, "2147483648")) << m;
  std::string off = "OFF\n3 2147483648 0\n0 0 0\n1 0 0\n0 1 0\n";
  for (int i = 0; i < 10; ++i) off += "3 0 1 2\n";
  m = invalid_message(write("huge.off", off));
  EXPECT_TRUE(contains(m, "2147483648")) << m;
  // Binary STL: 84 + 50 n must be the file size.
  std::string stl(80, 'x');
  uint32_t n = uint32_t(1) << 31;
  stl.append(reinterpret_cast<const char*>(&n), 4);
  stl.append(500, '\0');
  m = invalid_message(write("huge.stl", stl));
  EXPECT_TRUE(contains(m, "2147483648")) << m;
  // Parsing 2^31 records would take minutes; the header check takes microseconds.
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST_F(MeshLoader, RejectsNanCoordinate) {
  const std::string tri_faces = "3 0 1 2\n3 0 2 3\n";
  invalid_message(write("nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 1 1\nf 1 2 3\nf 1 3 4\n"));
  invalid_message(write("inf.obj", "v 0 0 0\nv 1 0 0\nv 1 inf 0\nv 0 1 1\nf 1 2 3\nf 1 3 4\n"));
  invalid_message(write("big.obj", "v 0 0 0\nv 1 0 0\nv 1 1e39 0\nv 0 1 1\nf 1 2 3\nf 1 3 4\n"));
  invalid_message(write("nan.off", "OFF\n4 2 0\n0 0 0\n1 0 0\nnan 1 0\n0 1 1\n" + tri_faces));
  invalid_message(write("nan_ascii.ply",
                        ply_header("ascii", 4, 2) + "0 0 0\n1 0 0\n1 nan 0\n0 1 1\n" + tri_faces));
  std::string ply = ply_header("binary_little_endian", 4, 2);
  append_floats(ply, {0, 0, 0, 1, 0, 0, 1, std::nanf(""), 0, 0, 1, 1});
  append_binary_face(ply, 0, 1, 2);
  append_binary_face(ply, 0, 2, 3);
  std::string m = invalid_message(write("nan_binary.ply", ply));
  EXPECT_TRUE(contains(m, "non-finite")) << m;
  invalid_message(write("nan_ascii.stl",
                        "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                        "vertex 0 nan 0\nendloop\nendfacet\nendsolid s\n"));
  std::string stl(80, ' ');
  uint32_t n = 1;
  stl.append(reinterpret_cast<const char*>(&n), 4);
  append_floats(stl, {0, 0, 1, 0, 0, 0, 1, 0, 0, std::numeric_limits<float>::infinity(), 1, 0});
  stl.append(2, '\0');
  invalid_message(write("inf_binary.stl", stl));
}

TEST_F(MeshLoader, RejectsUnknownExtension) {
  test::write_obj(test::make_icosahedron(), file("mesh.xyz"));
  for (const char* name : {"mesh.xyz", "mesh", "mesh.obj.gz"}) {
    try {
      load_mesh(file(name));
      ADD_FAILURE() << "expected Unsupported for " << name;
    } catch (const Unsupported& e) {
      EXPECT_EQ(std::string(e.what()).rfind(file(name).string() + ": ", 0), 0u) << e.what();
    }
  }
}

TEST_F(MeshLoader, RejectsFaceWithMissingVertex) {
  std::string m =
      invalid_message(write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n"));
  EXPECT_TRUE(contains(m, "face 2")) << m;
  invalid_message(write("bad.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"));
}

// Found by fuzz_mesh_obj: a face whose corners have no vertex index made OpenMesh's OBJ reader
// fail an assertion and abort the process (the CLI died of SIGABRT instead of exiting 2).
TEST_F(MeshLoader, RejectsObjFaceCornerWithoutVertexIndex) {
  const std::string verts = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  std::string m = invalid_message(write("slash.obj", verts + "f /2031\n"));
  EXPECT_TRUE(contains(m, "line 5: face corner '/2031' has no vertex index")) << m;
  invalid_message(write("junk.obj", verts + "f 1 2 x3\n"));
  invalid_message(write("tail.obj", verts + "f 1 2 3x/1\n"));
  // Texture and normal references stay fine.
  const std::string refs = "vt 0 0\nvn 0 0 1\nf 1/1/1 2//1 3/1\n";
  EXPECT_EQ(load_mesh(write("ok.obj", verts + refs)).stats.faces_read, 2);
}

// Found by fuzz_mesh_obj in CI: OpenMesh ends an OBJ keyword at any space character and trims
// '\r' in front of it, so "f\f..." and "\rf ..." are faces to it; the prescan used to skip them,
// and their corner "/1" reached the same assertion.
TEST_F(MeshLoader, ChecksObjLinesThatOpenMeshReadsAsFaces) {
  const std::string verts = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  for (const char* face : {"f\f/1 2 3\n", "\rf /1 2 3\n", "f\v1 2 /1\n", " \t f 1 2 /1\n"}) {
    std::string m = invalid_message(write("ff.obj", verts + face));
    EXPECT_TRUE(contains(m, "line 5: face corner '/1' has no vertex index")) << m;
  }
  // A vertex written "v\f" counts, so relative indices agree with OpenMesh's.
  EXPECT_EQ(load_mesh(write("fv.obj", verts + "v\f1 1 0\nf -1 -3 -2\n")).stats.faces_read, 2);
  std::string m = invalid_message(write("nan.obj", verts + "v\fnan 1 0\n"));
  EXPECT_TRUE(contains(m, "line 5: vertex has a missing")) << m;
  // A line starting with another space character is no face to OpenMesh either.
  EXPECT_EQ(load_mesh(write("skip.obj", verts + "\ff /1\n")).stats.faces_read, 1);
  invalid_message(write("big.obj", verts + "f 1 2 4294967299\n"));
}

// Found by a fuzz_mesh_obj/off campaign: OpenMesh reads an ASCII OFF after its first line as one
// stream of numbers, so vertex data may follow the counts on their line; the prescan started the
// vertices one line later, checked the wrong tokens as corner counts, and OpenMesh then read
// "-50787" as a face of four billion corners (minutes of CPU for a 359-byte file).
TEST_F(MeshLoader, ReadsOffInOpenMeshsTokenOrder) {
  LoadResult r = load_mesh(write("same_line.off", "OFF\n3 1 0 0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
  EXPECT_EQ(r.stats.faces_read, 1);
  r = load_mesh(write("split.off", "OFF\n3\n1\n0\n0 0\n0\n1 0 0\n0 1 0\n3 0 1 2\n"));
  EXPECT_EQ(r.stats.faces_read, 1);
  std::string m =
      invalid_message(write("neg.off", "OFF\n3 1 0 0 0\n0\n1 0 0\n0 1 0\n-50787 0 1\n"));
  EXPECT_TRUE(contains(m, "face 1 has a malformed corner count")) << m;
  m = invalid_message(write("keyword.off", "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
  EXPECT_TRUE(contains(m, "more than the OFF keyword on its first line")) << m;
  m = invalid_message(write("comment.off", "OFF\n3 1 0\n# a\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
  EXPECT_TRUE(contains(m, "line 3: has a comment")) << m;
  invalid_message(write("late.off", "# first\nOFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
}

TEST_F(MeshLoader, RejectsFileWithoutFaces) {
  std::string m = invalid_message(write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"));
  EXPECT_TRUE(contains(m, "no faces")) << m;
}

TEST_F(MeshLoader, RefusesFilesOverTheSizeLimit) {
  test::write_obj(test::make_icosphere(2), file("m.obj"));
  LoadParams p;
  p.max_file_bytes = 1000;
  try {
    load_mesh(file("m.obj"), p);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_TRUE(contains(e.what(), "limit")) << e.what();
  }
}

TEST_F(MeshLoader, DropsAndCountsDegenerateFaces) {
  // The icosahedron plus a face with a repeated corner and a face on three collinear points.
  TriangleMesh ico = test::make_icosahedron();
  test::write_obj(ico, file("ico.obj"));
  std::string obj = read_all(file("ico.obj"));
  obj += "v 0 0 0\nv 0.5 0 0\nv 1 0 0\nf 1 2 2\nf 13 14 15\n";
  LoadResult r = load_mesh(write("degenerate.obj", obj));
  EXPECT_EQ(r.stats.faces_read, 22);
  EXPECT_EQ(r.stats.degenerate_dropped, 2);
  EXPECT_EQ(r.stats.triangles, 20);
  EXPECT_EQ(r.mesh.positions.size(), 12u);  // the three collinear points are used by nothing
  EXPECT_NEAR(r.stats.surface_area, test::surface_area(ico), 1e-6);
}

TEST_F(MeshLoader, RepairsComplexEdge) {
  // Three triangles on the edge 1-2: OpenMesh refuses the third; it comes back on its own copies.
  const std::string obj =
      "v 0 0 0\nv 1 0 0\nv 0.5 1 0\nv 0.5 -1 0\nv 0.5 0 1\n"
      "f 1 2 3\nf 2 1 4\nf 1 2 5\n";
  LoadResult r = load_mesh(write("fin.obj", obj));
  EXPECT_EQ(r.stats.faces_read, 3);
  EXPECT_EQ(r.stats.triangles, 3);
  EXPECT_EQ(r.stats.faces_repaired, 1);
  EXPECT_EQ(r.stats.vertices_duplicated, 3);
  // Five file vertices and three copies; the fifth is used by the repaired face's copy only.
  EXPECT_EQ(r.mesh.positions.size(), 7u);
  EXPECT_NEAR(r.stats.surface_area, 0.5 + 0.5 + 0.5, 1e-6);
  // No edge is used by more than two triangles any more.
  std::map<std::pair<uint32_t, uint32_t>, int> uses;
  for (const auto& t : r.mesh.triangles)
    for (int k = 0; k < 3; ++k) uses[std::minmax(t[k], t[(k + 1) % 3])]++;
  for (const auto& [e, n] : uses) EXPECT_LE(n, 2);
  // The repaired face is the third one, in place, on the same positions.
  const auto& t = r.mesh.triangles[2];
  EXPECT_EQ(r.mesh.positions[t[0]], (std::array<float, 3>{0, 0, 0}));
  EXPECT_EQ(r.mesh.positions[t[2]], (std::array<float, 3>{0.5f, 0, 1}));
}

TEST_F(MeshLoader, RejectsDegenerateBoundingBox) {
  std::string m = invalid_message(write("point.obj", "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n"));
  EXPECT_TRUE(contains(m, "bounding box")) << m;
  m = invalid_message(write("line.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"));
  EXPECT_TRUE(contains(m, "bounding box")) << m;
}

TEST_F(MeshLoader, AcceptsFlatOpenGrid) {
  TriangleMesh grid = test::make_grid(2.0, 4);
  test::write_off(grid, file("grid.off"));
  LoadResult r = load_mesh(file("grid.off"));
  EXPECT_EQ(r.stats.triangles, 32);
  EXPECT_EQ(r.stats.bbox_min[2], 0.0f);
  EXPECT_EQ(r.stats.bbox_max[2], 0.0f);
  EXPECT_NEAR(r.stats.surface_area, 4.0, 1e-6);
}

TEST_F(MeshLoader, LoadsBinaryStlWhoseHeaderSaysSolid) {
  TriangleMesh ico = test::make_icosahedron();
  test::write_stl_binary(ico, file("b.stl"));
  std::string bytes = read_all(file("b.stl"));
  std::memcpy(bytes.data(), "solid pretending to be ascii", 28);
  LoadResult r = load_mesh(write("solid.stl", bytes));
  EXPECT_EQ(r.stats.triangles, 20);
  EXPECT_NEAR(r.stats.surface_area, test::surface_area(ico), 1e-6);
}

TEST_F(MeshLoader, IsDeterministic) {
  test::write_obj(test::make_torus(2, 0.5, 24, 12), file("t.obj"));
  LoadResult a = load_mesh(file("t.obj"));
  LoadResult b = load_mesh(file("t.obj"));
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
}

// The public scans (optional: skipped when ../shared/meshes is absent).
fs::path shared(const char* name) { return fs::path(STIPPLE_SHARED_MESHES) / name; }

TEST(SharedMeshes, SuzanneIsRepairedWithoutLosingFaces) {
  if (!fs::exists(shared("suzanne.obj"))) GTEST_SKIP() << "no " << shared("suzanne.obj");
  LoadResult r = load_mesh(shared("suzanne.obj"));
  EXPECT_EQ(r.stats.faces_read, 500);
  EXPECT_EQ(r.stats.polygons_triangulated, 468);
  EXPECT_GE(r.stats.faces_repaired, 1);
  // 32 triangles and 468 quads, each quad two triangles: nothing lost.
  EXPECT_EQ(r.stats.triangles, 32 + 2 * 468);
  EXPECT_EQ(r.stats.degenerate_dropped, 0);
}

TEST(SharedMeshes, AllLoadWithTheirFaceCounts) {
  const std::pair<const char*, int64_t> meshes[] = {{"stanford-bunny.obj", 69451},
                                                    {"horse.ply", 96966},
                                                    {"spot.obj", 5856},
                                                    {"fandisk.obj", 12946},
                                                    {"teapot.obj", 6320},
                                                    {"suzanne.obj", 500},
                                                    {"cow.obj", 5804},
                                                    {"woody.obj", 1267},
                                                    {"beetle.obj", 2053}};
  for (const auto& [name, faces] : meshes) {
    if (!fs::exists(shared(name))) GTEST_SKIP() << "no " << shared(name);
    SCOPED_TRACE(name);
    LoadResult r = load_mesh(shared(name));
    EXPECT_EQ(r.stats.faces_read, faces);
    // No face lost: every face becomes at least one triangle or is counted as degenerate.
    EXPECT_GE(r.stats.triangles + r.stats.degenerate_dropped, faces);
    if (r.stats.polygons_triangulated == 0) {
      EXPECT_EQ(r.stats.triangles + r.stats.degenerate_dropped, faces);
    }
    EXPECT_GT(r.stats.surface_area, 0);
    EXPECT_EQ(r.stats.vertices_duplicated, 3 * r.stats.faces_repaired);
  }
}

}  // namespace
}  // namespace stipple
