// Scene uploads over real HTTP on 127.0.0.1 (proto/scene-format.md): a .glb or .gltf is built by
// a real worker through the CLI's build_scene, its scene files and per-object hierarchies are
// served like any result; hostile glTF gets a problem naming the fault and the server goes on.
#include "api_fixture.h"
#include "colour_assets.h"
#include "gltf_test_scenes.h"
#include "mesh_generators.h"

namespace stipple::test {
namespace {

std::string glb_bytes(const GltfDoc& doc) {
  const std::vector<uint8_t> b = doc.to_glb();
  return std::string(b.begin(), b.end());
}

// GETs base + "/scene.json" into `scene`; a fatal failure unless it is served with 200.
void get_scene_index(httplib::Client& cli, const std::string& base, nlohmann::json& scene) {
  auto index = cli.Get(base + "/scene.json");
  ASSERT_TRUE(index);
  ASSERT_EQ(index->status, 200) << index->body;
  scene = nlohmann::json::parse(index->body);
}

TEST_F(ServerApiTest, GlbUploadsBuildAsScenesAndServeTheirFiles) {
  ServerProcess& s = start();
  auto cli = s.client();
  nlohmann::json job = build(glb_bytes(make_heartbeat()), "heart.glb", R"({"points":2000})");
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  const std::string base = "/v1/jobs/" + job["id"].get<std::string>();
  nlohmann::json scene;
  ASSERT_NO_FATAL_FAILURE(get_scene_index(cli, base, scene));
  EXPECT_EQ(scene["version"], 2);
  ASSERT_EQ(scene["objects"].size(), 2u);
  EXPECT_EQ(scene["objects"][1]["name"], "heart");
  EXPECT_EQ(scene["clips"][0]["name"], "beat");
  auto glb = cli.Get(base + "/scene.glb");
  ASSERT_TRUE(glb);
  EXPECT_EQ(glb->status, 200);
  EXPECT_EQ(glb->get_header_value("Content-Type"), "model/gltf-binary");
  EXPECT_EQ(glb->body.substr(0, 4), "glTF");
  for (const char* f : {"hierarchy.drc", "mesh.drc", "stats.json"}) {
    auto r = cli.Get(base + "/objects/1/" + f);
    ASSERT_TRUE(r) << f;
    EXPECT_EQ(r->status, 200) << f << ": " << r->body;
    EXPECT_FALSE(r->get_header_value("ETag").empty()) << f;
  }
  // The previews show frames of the first clip.
  EXPECT_EQ(job["result"]["files"].count("preview.png"), 1u) << job.dump();
  auto preview = cli.Get(base + "/preview.png");
  ASSERT_TRUE(preview);
  EXPECT_EQ(preview->status, 200);
  EXPECT_EQ(preview->get_header_value("Content-Type"), "image/png");
  auto missing = cli.Get(base + "/objects/7/hierarchy.drc");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  // A single-mesh file name is not part of a scene result.
  auto none = cli.Get(base + "/hierarchy.drc");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 404);
}

// An OBJ of `count` groups (an icosphere each, side by side), or of none when count is 0.
std::string grouped_obj(int count) {
  const TriangleMesh ball = make_icosphere(2);
  std::string obj;
  for (int g = 0; g < std::max(count, 1); ++g) {
    if (count > 0) obj += "o ball" + std::to_string(g) + "\n";
    for (const auto& p : ball.positions)
      obj += "v " + std::to_string(p[0] + 3.0 * g) + " " + std::to_string(p[1]) + " " +
             std::to_string(p[2]) + "\n";
    const size_t base = size_t(g) * ball.positions.size() + 1;
    for (const auto& t : ball.triangles)
      obj += "f " + std::to_string(base + t[0]) + " " + std::to_string(base + t[1]) + " " +
             std::to_string(base + t[2]) + "\n";
  }
  return obj;
}

TEST_F(ServerApiTest, ObjUploadsOfSeveralGroupsBuildAsScenesAsInTheCli) {
  ServerProcess& s = start();
  auto cli = s.client();
  nlohmann::json job = build(grouped_obj(3), "three.obj", R"({"points":1500})");
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  const std::string base = "/v1/jobs/" + job["id"].get<std::string>();
  nlohmann::json scene;
  ASSERT_NO_FATAL_FAILURE(get_scene_index(cli, base, scene));
  ASSERT_EQ(scene["objects"].size(), 3u);
  EXPECT_EQ(scene["objects"][2]["name"], "ball2");
  auto obj1 = cli.Get(base + "/objects/1/hierarchy.drc");
  ASSERT_TRUE(obj1);
  EXPECT_EQ(obj1->status, 200);
  // One group (or none) stays one mesh.
  nlohmann::json one = build(grouped_obj(1), "one.obj", R"({"points":500})");
  ASSERT_EQ(one["status"], "succeeded") << one.dump();
  EXPECT_EQ(one["result"]["files"].count("hierarchy.drc"), 1u) << one.dump();
  EXPECT_EQ(one["result"]["files"].count("scene.json"), 0u) << one.dump();
}

// Issue 11's follow-up: a .gltf with its buffer beside it, uploaded as one .zip, is a scene.
TEST_F(ServerApiTest, ZippedGltfWithItsFilesBuildsAsAScene) {
  ServerProcess& s = start();
  auto cli = s.client();
  const GltfDoc heart = make_heartbeat();
  const std::filesystem::path zip = dir_ / "heart.zip";
  write_zip(zip, {{"model/heart.gltf", heart.to_gltf("heart.bin")},
                  {"model/heart.bin", std::string(heart.bin.begin(), heart.bin.end())}});
  std::ifstream in(zip, std::ios::binary);
  nlohmann::json job = build(std::string((std::istreambuf_iterator<char>(in)), {}), "heart.zip",
                             R"({"points":1500})");
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  nlohmann::json scene;
  ASSERT_NO_FATAL_FAILURE(get_scene_index(cli, "/v1/jobs/" + job["id"].get<std::string>(), scene));
  ASSERT_EQ(scene["objects"].size(), 2u);
  EXPECT_EQ(scene["objects"][1]["name"], "heart");
  EXPECT_EQ(job["result"]["files"].count("objects/1/hierarchy.drc"), 1u) << job.dump();
}

TEST_F(ServerApiTest, RawGltfBodiesTakeTheFormatFromTheGltfContentType) {
  ServerProcess& s = start();
  auto cli = s.client();
  auto r = cli.Post("/v1/jobs?options=%7B%22points%22%3A500%7D", make_static_three().to_gltf(),
                    "model/gltf+json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  nlohmann::json job = wait_for_job(s, parse_json(r)["id"]);
  EXPECT_EQ(job["status"], "succeeded") << job.dump();
}

TEST_F(ServerApiTest, HostileGltfGetsAProblemNamingTheFaultAndTheServerGoesOn) {
  ServerProcess& s = start();
  auto cli = s.client();
  // Cheap checks at the door: a GLB whose header lies about its length, a .gltf that is no JSON.
  std::string lying = glb_bytes(make_heartbeat());
  lying[8] = char(lying[8] + 4);
  auto r = upload(cli, lying, "lying.glb", "{}");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422) << r->body;
  EXPECT_NE(r->body.find("GLB header declares"), std::string::npos) << r->body;
  r = upload(cli, "ply\nnot a gltf", "x.gltf", "{}");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422) << r->body;
  // The worker's reader: an external URI fails the job as the input's fault, naming the URI.
  GltfDoc external = make_keyed_triangle();
  std::string text = external.to_gltf();
  const size_t at = text.find("data:application/octet-stream;base64,");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, text.find('"', at) - at, "../secret.bin");
  r = upload(cli, text, "external.gltf", R"({"points":300})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  nlohmann::json job = wait_for_job(s, parse_json(r)["id"], std::chrono::seconds(60));
  EXPECT_EQ(job["status"], "failed") << job.dump();
  EXPECT_EQ(job["error"]["fault"], "input") << job.dump();
  EXPECT_NE(job["error"].value("detail", "").find("../secret.bin"), std::string::npos)
      << job.dump();
  EXPECT_EQ(job["attempts"], 1);
  nlohmann::json good = build(glb_bytes(make_keyed_triangle()), "ok.glb", R"({"points":300})");
  EXPECT_EQ(good["status"], "succeeded") << good.dump();
}

// Issue 10: per-object points and styles in the job options. Bad fields are refused at the door
// (400); an object the scene does not have fails the job as the input's fault, naming the known
// objects; the chosen style is the object's default in scene.json. (SQLite store.)
TEST_F(ServerApiTest, ObjectsOptionSetsCountsAndStylesAndUnknownNamesFailTheJob) {
  ServerProcess& s = start();
  auto cli = s.client();
  nlohmann::json job =
      build(glb_bytes(make_heartbeat()), "heart.glb",
            R"({"points":2000,"objects":{"heart":{"points":400,"style":"shaded"}}})");
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  EXPECT_EQ(job["options"]["objects"]["heart"]["style"], "shaded") << job.dump();
  auto index = cli.Get("/v1/jobs/" + job["id"].get<std::string>() + "/scene.json");
  ASSERT_TRUE(index);
  ASSERT_EQ(index->status, 200) << index->body;
  const nlohmann::json scene = nlohmann::json::parse(index->body);
  EXPECT_EQ(scene["objects"][1]["style"], "shaded");
  EXPECT_EQ(scene["objects"][1]["points_requested"], 400);
  EXPECT_EQ(scene["objects"][0]["points_requested"], 1600);
  EXPECT_FALSE(scene["objects"][0].contains("style"));
  // At the door: a style out of the enum, a negative count.
  for (const char* bad :
       {R"({"objects":{"heart":{"style":"glowing"}}})", R"({"objects":{"heart":{"points":-5}}})"}) {
    auto r = upload(cli, glb_bytes(make_heartbeat()), "heart.glb", bad);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json");
    EXPECT_NE(r->body.find("object 'heart'"), std::string::npos) << r->body;
  }
  // In the worker: no object 'lung' in the heartbeat.
  auto r = upload(cli, glb_bytes(make_heartbeat()), "heart.glb",
                  R"({"points":1000,"objects":{"lung":{"points":100}}})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 202) << r->body;
  nlohmann::json failed = wait_for_job(s, parse_json(r)["id"], std::chrono::seconds(60));
  EXPECT_EQ(failed["status"], "failed") << failed.dump();
  EXPECT_EQ(failed["error"]["fault"], "input") << failed.dump();
  EXPECT_NE(failed["error"]
                .value("detail", "")
                .find("names no object 'lung' (the objects: shell, heart)"),
            std::string::npos)
      << failed.dump();
  EXPECT_EQ(failed["attempts"], 1);
  // A single mesh has no objects to name.
  nlohmann::json mesh = build(mesh_file(make_icosphere(2), "ball.ply"), "ball.ply",
                              R"({"points":300,"objects":{"ball":{"style":"shaded"}}})");
  EXPECT_EQ(mesh["status"], "failed") << mesh.dump();
  EXPECT_NE(mesh["error"].value("detail", "").find("option 'objects' is for scenes"),
            std::string::npos)
      << mesh.dump();
}

}  // namespace
}  // namespace stipple::test
