// Scene uploads over real HTTP on 127.0.0.1 (proto/scene-format.md): a .glb or .gltf is built by
// a real worker through the CLI's build_scene, its scene files and per-object hierarchies are
// served like any result; hostile glTF gets a problem naming the fault and the server goes on.
#include "api_fixture.h"
#include "gltf_test_scenes.h"

namespace stipple::test {
namespace {

std::string glb_bytes(const GltfDoc& doc) {
  const std::vector<uint8_t> b = doc.to_glb();
  return std::string(b.begin(), b.end());
}

TEST_F(ServerApiTest, GlbUploadsBuildAsScenesAndServeTheirFiles) {
  ServerProcess& s = start();
  auto cli = s.client();
  nlohmann::json job = build(glb_bytes(make_heartbeat()), "heart.glb", R"({"points":2000})");
  ASSERT_EQ(job["status"], "succeeded") << job.dump();
  const std::string base = "/v1/jobs/" + job["id"].get<std::string>();
  auto index = cli.Get(base + "/scene.json");
  ASSERT_TRUE(index);
  ASSERT_EQ(index->status, 200) << index->body;
  const nlohmann::json scene = nlohmann::json::parse(index->body);
  EXPECT_EQ(scene["version"], 1);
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

}  // namespace
}  // namespace stipple::test
