// `stipple build scene.glb`: one hierarchy per object on the rest pose, points shared by area,
// every point on its object's rest triangle; hostile files exit 2 and write nothing.
#include "scene/scene_build.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "colour_assets.h"
#include "errors/errors.h"
#include "format/hierarchy_ply.h"
#include "gltf_test_scenes.h"
#include "gltf_validator.h"
#include "mesh_generators.h"
#include "scene/gltf_reader.h"
#include "scene/scene_eval.h"
#include "scene/scene_glb.h"
#include "scene_test_support.h"

namespace stipple {
namespace {

namespace fs = std::filesystem;

using test::bbox_diagonal;

fs::path temp_dir(const std::string& name) { return test::fresh_temp_dir("scene_build", name); }

JobOptions with_points(int64_t points, int threads) {
  JobOptions o;
  o.points = points;
  o.threads = threads;
  return o;
}

TEST(SceneBuild, OneHierarchyPerObjectSharedByAreaWithPointsOnTheirFaces) {
  const fs::path dir = temp_dir("static");
  test::write_bytes(dir / "three.glb", test::make_static_three().to_glb());
  const SceneBuildResult r = build_scene(dir / "three.glb", dir / "out", with_points(3000, 2));
  const Scene s = read_gltf(dir / "three.glb").scene;
  const ScenePose rest = evaluate_scene(s);
  const double tol = 1e-5 * bbox_diagonal(rest);
  const nlohmann::json& objects = r.index["objects"];
  ASSERT_EQ(objects.size(), 3u);
  EXPECT_EQ(objects[2]["name"], "ball");
  EXPECT_EQ(r.index["input"]["line_primitives_skipped"], 1);
  double total_area = 0;
  for (double a : s.rest_area) total_area += a;
  int64_t total = 0;
  for (size_t k = 0; k < 3; ++k) {
    const PointHierarchy h = read_hierarchy_ply(
        dir / "out" / objects[k]["directory"].get<std::string>() / "hierarchy.ply");
    EXPECT_EQ(int64_t(h.size()), objects[k]["points"].get<int64_t>());
    total += int64_t(h.size());
    // Shared by area: the requested count is the object's share of 3000.
    const double share = objects[k]["surface_area"].get<double>() / total_area;
    EXPECT_NEAR(objects[k]["points_requested"].get<double>(), 3000 * share, 1.0);
    // Every point on its face: mesh.drc face -> scene triangle -> rest corners.
    const auto& tri_of_face = objects[k]["faces"]["triangle"];
    const size_t t0 = s.objects.triangle_begin[k];
    for (size_t i = 0; i < h.size(); ++i) {
      const auto& t = s.triangles[t0 + tri_of_face[size_t(h.face[i])].get<size_t>()];
      const double u = h.uv[i][0], v = h.uv[i][1];
      for (size_t e = 0; e < 3; ++e) {
        const double p = (1 - u - v) * rest.positions[t[0]][e] + u * rest.positions[t[1]][e] +
                         v * rest.positions[t[2]][e];
        ASSERT_NEAR(h.position[i][e], p, tol) << "object " << k << " point " << i;
      }
    }
  }
  EXPECT_EQ(total, r.points);
  EXPECT_NEAR(double(total), 3000.0, 300.0);
  EXPECT_TRUE(fs::exists(dir / "out" / "scene.json"));
  for (const auto& e : fs::directory_iterator(dir / "out" / "objects"))
    EXPECT_TRUE(e.is_directory()) << e.path() << " left behind";
  fs::remove_all(dir);
}

TEST(SceneBuild, SameInputAndSeedGiveTheSameBytes) {
  const fs::path dir = temp_dir("determinism");
  test::write_bytes(dir / "heart.glb", test::make_heartbeat().to_glb());
  build_scene(dir / "heart.glb", dir / "a", with_points(1500, 1));
  build_scene(dir / "heart.glb", dir / "b", with_points(1500, 2));
  auto bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  for (const char* f : {"objects/0/hierarchy.drc", "objects/1/hierarchy.drc", "scene.glb"})
    EXPECT_EQ(bytes(dir / "a" / f), bytes(dir / "b" / f)) << f;
  fs::remove_all(dir);
}

// A glTF with its buffer in a file of a subfolder (a user's export), loose and zipped.
TEST(SceneBuild, GltfWithItsFilesInAZipBuildsTheSameSceneAsTheLooseFiles) {
  const fs::path dir = temp_dir("zip");
  const test::GltfDoc heart = test::make_heartbeat();
  fs::create_directories(dir / "loose" / "data");
  test::write_text(dir / "loose" / "heart.gltf", heart.to_gltf("data/heart%20beat.bin"));
  test::write_bytes(dir / "loose" / "data" / "heart beat.bin", heart.bin);
  test::write_zip(dir / "heart.zip", test::folder_entries(dir / "loose"));
  EXPECT_TRUE(is_scene_file(dir / "heart.zip"));
  test::write_zip(dir / "mesh.zip", {{"m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"}});
  EXPECT_FALSE(is_scene_file(dir / "mesh.zip"));  // an OBJ in a zip stays one mesh
  build_scene(dir / "loose" / "heart.gltf", dir / "a", with_points(1500, 1));
  build_scene(dir / "heart.zip", dir / "b", with_points(1500, 1));
  auto bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  for (const char* f :
       {"objects/0/hierarchy.drc", "objects/1/hierarchy.drc", "scene.glb", "scene.json"})
    EXPECT_EQ(bytes(dir / "a" / f), bytes(dir / "b" / f)) << f;
  // A missing buffer names the archive and the entry's URI, not the extraction folder.
  test::write_zip(dir / "broken.zip", {{"heart.gltf", heart.to_gltf("data/gone.bin")}});
  try {
    build_scene(dir / "broken.zip", dir / "c", with_points(1500, 1));
    ADD_FAILURE() << "no error";
  } catch (const InvalidInput& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind((dir / "broken.zip").string() + ": heart.gltf", 0), 0u) << m;
    EXPECT_EQ(m.find("stipple-zip-"), std::string::npos) << m;
  }
  fs::remove_all(dir);
}

int run_cli(const std::string& args, const fs::path& err) {
  const std::string cmd =
      "'" STIPPLE_CLI_BIN "' " + args + " 2> '" + err.string() + "' > /dev/null";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(SceneBuild, CliBuildsAGlbAndRefusesAHostileOneWithStatusTwo) {
  const fs::path dir = temp_dir("cli");
  test::write_bytes(dir / "keyed.glb", test::make_keyed_triangle().to_glb());
  EXPECT_EQ(run_cli("build '" + (dir / "keyed.glb").string() + "' -o '" + (dir / "ok").string() +
                        "' --points 200",
                    dir / "err.txt"),
            0);
  EXPECT_TRUE(fs::exists(dir / "ok" / "scene.json"));
  test::GltfDoc hostile = test::make_bending_cylinder();
  hostile.json["skins"][0]["joints"] = {2, 99};
  test::write_bytes(dir / "hostile.glb", hostile.to_glb());
  EXPECT_EQ(
      run_cli("build '" + (dir / "hostile.glb").string() + "' -o '" + (dir / "bad").string() + "'",
              dir / "err.txt"),
      2);
  std::ifstream err(dir / "err.txt");
  const std::string text((std::istreambuf_iterator<char>(err)), {});
  EXPECT_NE(text.find("hostile.glb: skin 0 names joint node 99"), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  EXPECT_FALSE(fs::exists(dir / "bad"));
  fs::remove_all(dir);
}

// Object k's triangle f of `s` at `pose`, as three corners.
std::array<std::array<double, 3>, 3> corners(const Scene& s, const ScenePose& pose, size_t k,
                                             size_t f) {
  const auto& t = s.triangles[s.objects.triangle_begin[k] + f];
  return {pose.positions[t[0]], pose.positions[t[1]], pose.positions[t[2]]};
}

// scene.glb holds the faces the hierarchies index (face f of object k is its triangle f), with the
// input's pose at every time of every clip: a renderer needs nothing else.
TEST(SceneBuild, SceneGlbPlaysLikeTheInputWithTheHierarchyFaces) {
  const fs::path dir = temp_dir("scene_glb");
  for (const auto& [name, doc] : {std::pair{"heart.glb", test::make_heartbeat()},
                                  std::pair{"cylinder.glb", test::make_bending_cylinder()}}) {
    test::write_bytes(dir / name, doc.to_glb());
    const fs::path out = dir / (std::string(name) + ".out");
    const SceneBuildResult r = build_scene(dir / name, out, with_points(800, 2));
    EXPECT_EQ(r.index["version"], 2);
    EXPECT_EQ(r.index["scene"], "scene.glb");
    const Scene in = read_gltf(dir / name).scene;
    const Scene played = read_gltf(out / "scene.glb").scene;
    ASSERT_EQ(played.objects.name, in.objects.name);
    ASSERT_EQ(played.clips.name, in.clips.name);
    // scene.glb's positions are Draco-quantized at 20 bits: each coordinate within half a step of
    // the mesh's largest side (here 2: 9.5e-7), under this bound.
    const double tol = 1e-6 * bbox_diagonal(evaluate_scene(in));
    for (int step = 0; step <= 10; ++step) {
      const PoseParams at{0, in.clips.duration[0] * step / 10.0};
      const ScenePose a = evaluate_scene(in, at), b = evaluate_scene(played, at);
      for (size_t k = 0; k < in.objects.size(); ++k) {
        const auto& faces = r.index["objects"][k]["faces"]["triangle"];
        ASSERT_EQ(played.objects.triangle_count[k], faces.size());
        for (size_t f = 0; f < faces.size(); ++f) {
          const auto ca = corners(in, a, k, faces[f].get<size_t>()), cb = corners(played, b, k, f);
          for (size_t c = 0; c < 3; ++c)
            for (size_t e = 0; e < 3; ++e)
              ASSERT_NEAR(ca[c][e], cb[c][e], tol) << name << " object " << k << " face " << f;
        }
      }
    }
  }
  fs::remove_all(dir);
}

// scene.glb is Draco-compressed (sequential: the face order is the hierarchies'), smaller than
// the same file with plain accessors, and reads as it within the quantization bound.
TEST(SceneBuild, DracoSceneGlbIsSmallerThanThePlainOneAndReadsAlike) {
  const fs::path dir = temp_dir("draco_glb");
  for (const auto& [name, doc] : {std::pair{"heart.glb", test::make_heartbeat()},
                                  std::pair{"cylinder.glb", test::make_bending_cylinder()}}) {
    test::write_bytes(dir / name, doc.to_glb());
    const SceneBuildResult r = build_scene(dir / name, dir / "out", with_points(800, 1));
    const Scene in = read_gltf(dir / name).scene;
    std::vector<std::vector<uint32_t>> kept;
    for (const auto& o : r.index["objects"])
      kept.push_back(o["faces"]["triangle"].get<std::vector<uint32_t>>());
    SceneGlbParams plain_params;
    plain_params.draco = false;
    const std::vector<uint8_t> plain = build_scene_glb(in, kept, plain_params).bytes;
    const uint64_t draco = fs::file_size(dir / "out" / "scene.glb");
    std::printf("%s: scene.glb %zu bytes plain, %llu bytes with Draco (%.2fx)\n", name,
                plain.size(), static_cast<unsigned long long>(draco),
                double(draco) / double(plain.size()));
    EXPECT_LT(double(draco), 0.8 * double(plain.size())) << name;
    const Scene a = read_gltf_from_bytes(plain, "plain.glb").scene;
    const Scene b = read_gltf(dir / "out" / "scene.glb").scene;
    ASSERT_EQ(a.triangles, b.triangles) << name;
    ASSERT_EQ(a.joints, b.joints) << name;
    ASSERT_EQ(a.weights, b.weights) << name;
    ASSERT_EQ(a.morph_deltas, b.morph_deltas) << name;
    for (size_t v = 0; v < a.positions.size(); ++v)
      for (size_t e = 0; e < 3; ++e)
        ASSERT_NEAR(a.positions[v][e], b.positions[v][e], 2.0 / ((1 << 20) - 1) / 2 + 1e-7);
    fs::remove_all(dir / "out");
  }
  fs::remove_all(dir);
}

// Acceptance 1: an OBJ with three groups builds as a scene of three static objects; an OBJ with
// one group stays one mesh (the pipeline's own output, as before).
TEST(SceneBuild, ObjWithThreeGroupsBuildsThreeObjectsAndOneGroupStaysOneMesh) {
  const fs::path dir = temp_dir("obj");
  std::ofstream obj(dir / "three.obj");
  size_t base = 0;
  const TriangleMesh parts[3] = {test::make_cube(2), test::make_icosphere(1),
                                 test::make_torus(1.0, 0.3, 12, 6)};
  const char* names[3] = {"cube", "ball", "ring"};
  for (size_t g = 0; g < 3; ++g) {
    obj << "g " << names[g] << "\n";
    for (const auto& p : parts[g].positions)
      obj << "v " << p[0] + 4.0f * float(g) << " " << p[1] << " " << p[2] << "\n";
    for (const auto& t : parts[g].triangles)
      obj << "f " << base + t[0] + 1 << " " << base + t[1] + 1 << " " << base + t[2] + 1 << "\n";
    base += parts[g].positions.size();
  }
  obj.close();
  std::ofstream(dir / "one.obj") << "g only\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  EXPECT_TRUE(is_scene_file(dir / "three.obj"));
  EXPECT_FALSE(is_scene_file(dir / "one.obj"));
  ASSERT_EQ(run_cli("build '" + (dir / "three.obj").string() + "' -o '" + (dir / "out").string() +
                        "' --points 1500",
                    dir / "err.txt"),
            0);
  std::ifstream in(dir / "out" / "scene.json");
  const nlohmann::json index = nlohmann::json::parse(in);
  ASSERT_EQ(index["objects"].size(), 3u);
  for (size_t g = 0; g < 3; ++g) {
    EXPECT_EQ(index["objects"][g]["name"], names[g]);
    EXPECT_TRUE(fs::exists(dir / "out" / "objects" / std::to_string(g) / "hierarchy.drc"));
  }
  EXPECT_EQ(read_gltf(dir / "out" / "scene.glb").scene.objects.size(), 3u);
  ASSERT_EQ(run_cli("build '" + (dir / "one.obj").string() + "' -o '" + (dir / "one").string() +
                        "' --points 200",
                    dir / "err.txt"),
            0);
  EXPECT_TRUE(fs::exists(dir / "one" / "hierarchy.drc"));
  EXPECT_FALSE(fs::exists(dir / "one" / "scene.json"));
  fs::remove_all(dir);
}

// `stipple render` of a scene folder: one frame at a time of a clip with per-object styles, an
// image sequence, `stipple export` of the points at a time, and an unknown object named in
// --style refused with the known ones (exit 2).
TEST(SceneBuild, CliRendersFramesOfAScene) {
  const fs::path dir = temp_dir("render");
  test::write_bytes(dir / "heart.glb", test::make_heartbeat().to_glb());
  std::string out(1, '\'');  // built piecewise: GCC 12 warns falsely (-Wrestrict) on "'" + s
  out.append((dir / "out").string()).push_back('\'');
  ASSERT_EQ(run_cli("build '" + (dir / "heart.glb").string() + "' -o " + out + " --points 3000",
                    dir / "err.txt"),
            0);
  EXPECT_EQ(
      run_cli("render " + out + " -o '" + (dir / "f.png").string() +
                  "' --time 0.3 --clip beat --style shell=transparent,heart=shaded --width 128 "
                  "--height 128",
              dir / "err.txt"),
      0);
  EXPECT_GT(fs::file_size(dir / "f.png"), 100u);
  EXPECT_EQ(run_cli("render " + out + " --frames 3 --fps 30 -o '" + (dir / "frames").string() +
                        "' --width 64 --height 64",
                    dir / "err.txt"),
            0);
  for (const char* f : {"frame_0000.png", "frame_0001.png", "frame_0002.png"})
    EXPECT_TRUE(fs::exists(dir / "frames" / f)) << f;
  // `stipple export` of the scene: every point at that time, with its object.
  EXPECT_EQ(run_cli("export " + out + " -o '" + (dir / "points.ply").string() + "' --time 0.3",
                    dir / "err.txt"),
            0);
  std::ifstream ply(dir / "points.ply", std::ios::binary);
  const std::string head((std::istreambuf_iterator<char>(ply)), {});
  EXPECT_NE(head.find("property int object"), std::string::npos);
  EXPECT_NE(head.find("element vertex 3"), std::string::npos);
  EXPECT_EQ(run_cli("render " + out + " -o '" + (dir / "g.png").string() + "' --style lung=shaded",
                    dir / "err.txt"),
            2);
  std::ifstream err(dir / "err.txt");
  const std::string text((std::istreambuf_iterator<char>(err)), {});
  EXPECT_NE(text.find("shell, heart"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(dir / "g.png"));
  fs::remove_all(dir);
}

// Issue 10: the options' per-object counts and styles. A named count is the object's own; the
// objects not named share what is left of `points` by area; the style becomes scene.json's.
TEST(SceneBuild, ObjectsOptionGivesOwnCountsAndStylesAndTheRestSharesByArea) {
  const fs::path dir = temp_dir("objects");
  test::write_bytes(dir / "three.glb", test::make_static_three().to_glb());
  JobOptions o = with_points(4000, 2);
  o.objects["ball"] = {600, "transparent"};
  o.objects["box"] = {-1, "shaded"};  // a style only: box still shares by area
  const SceneBuildResult r = build_scene(dir / "three.glb", dir / "out", o);
  const nlohmann::json& objects = r.index["objects"];
  ASSERT_EQ(objects.size(), 3u);
  EXPECT_EQ(objects[2]["points_requested"], 600);
  EXPECT_NEAR(objects[2]["points"].get<double>(), 600, 30);
  const double a0 = objects[0]["surface_area"], a1 = objects[1]["surface_area"];
  EXPECT_NEAR(objects[0]["points_requested"].get<double>(), 3400 * a0 / (a0 + a1), 1.0);
  EXPECT_NEAR(objects[1]["points_requested"].get<double>(), 3400 * a1 / (a0 + a1), 1.0);
  EXPECT_EQ(objects[2]["style"], "transparent");
  EXPECT_EQ(objects[0]["style"], "shaded");
  EXPECT_FALSE(objects[1].contains("style"));
  // Each object's own files record its own options, never the scene's objects.
  std::ifstream stats(dir / "out" / "objects" / "2" / "stats.json");
  EXPECT_FALSE(nlohmann::json::parse(stats)["options"].contains("objects"));
  // Named counts beyond `points`: the others get the floor.
  JobOptions big = with_points(1000, 2);
  big.objects["ball"] = {1500, ""};
  const SceneBuildResult b = build_scene(dir / "three.glb", dir / "big", big);
  EXPECT_EQ(b.index["objects"][0]["points_requested"], 100);
  EXPECT_EQ(b.index["objects"][2]["points_requested"], 1500);
  fs::remove_all(dir);
}

TEST(SceneBuild, ObjectsOptionNamingNoObjectFailsListingTheKnownOnesAndWritesNothing) {
  const fs::path dir = temp_dir("objects_unknown");
  test::write_bytes(dir / "heart.glb", test::make_heartbeat().to_glb());
  JobOptions o = with_points(1000, 1);
  o.objects["lung"] = {200, ""};
  try {
    build_scene(dir / "heart.glb", dir / "out", o);
    ADD_FAILURE() << "accepted an unknown object";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("heart.glb: option 'objects' names no object 'lung' "
                                         "(the objects: shell, heart)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  // The CLI: --objects FILE.json; exit 2 and one line, for an unknown name and a bad style.
  std::ofstream(dir / "lung.json") << R"({"lung": {"points": 10}})";
  std::ofstream(dir / "bad.json") << R"({"heart": {"style": "glowing"}})";
  std::ofstream(dir / "good.json") << R"({"heart": {"points": 300, "style": "shaded"}})";
  const std::string in = "build '" + (dir / "heart.glb").string() + "' --points 1000 -o '";
  for (const char* f : {"lung.json", "bad.json"}) {
    EXPECT_EQ(run_cli(in + (dir / "cli").string() + "' --objects '" + (dir / f).string() + "'",
                      dir / "err.txt"),
              2)
        << f;
    std::ifstream err(dir / "err.txt");
    const std::string text((std::istreambuf_iterator<char>(err)), {});
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
    EXPECT_NE(text.find(std::string(f) == "lung.json" ? "(the objects: shell, heart)"
                                                      : "bad.json: option 'objects'"),
              std::string::npos)
        << text;
    EXPECT_FALSE(fs::exists(dir / "cli"));
  }
  ASSERT_EQ(
      run_cli(in + (dir / "cli").string() + "' --objects '" + (dir / "good.json").string() + "'",
              dir / "err.txt"),
      0);
  std::ifstream index(dir / "cli" / "scene.json");
  const nlohmann::json j = nlohmann::json::parse(index);
  EXPECT_EQ(j["objects"][1]["style"], "shaded");
  EXPECT_EQ(j["objects"][1]["points_requested"], 300);
  fs::remove_all(dir);
}

// The scene.glb of every test scene passes the Khronos validator with 0 errors.
TEST(SceneBuild, SceneGlbPassesTheKhronosValidator) {
  if (!test::gltf_validator_available()) GTEST_SKIP() << test::kNoGltfValidator;
  const fs::path dir = temp_dir("validator");
  std::vector<fs::path> files;
  for (const auto& [name, doc] : {std::pair{"heart", test::make_heartbeat()},
                                  std::pair{"cylinder", test::make_bending_cylinder()},
                                  std::pair{"three", test::make_static_three()},
                                  std::pair{"keyed", test::make_keyed_triangle()}}) {
    test::write_bytes(dir / (std::string(name) + ".glb"), doc.to_glb());
    build_scene(dir / (std::string(name) + ".glb"), dir / name, with_points(300, 1));
    fs::rename(dir / name / "scene.glb", dir / (std::string(name) + "_scene.glb"));
    files.push_back(dir / (std::string(name) + "_scene.glb"));
  }
  const auto [status, text] = test::validate_gltf(files, dir / "report.txt");
  EXPECT_EQ(status, 0) << text;
  EXPECT_NE(text.find("heart_scene.glb: 0 errors"), std::string::npos) << text;
  EXPECT_NE(text.find("cylinder_scene.glb: 0 errors"), std::string::npos) << text;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace stipple
