// Issue 11 over real HTTP: a checkerboard-textured sphere (OBJ + MTL + PNG) uploaded as one .zip,
// as the raw body (application/zip) and as the multipart `mesh` part, builds a hierarchy with
// per-point colour; a zip bomb and an escaping entry fail their jobs with fault "input".
#include <gtest/gtest.h>

#include "api_fixture.h"
#include "colour_assets.h"

namespace stipple::test {
namespace {

// The optional attribute names of hierarchy.drc appear in its metadata.
bool has_colour_attributes(const std::string& drc) {
  return drc.find("albedo") != std::string::npos && drc.find("colour") != std::string::npos;
}

class ServerColourTest : public ServerApiTest {
 protected:
  // r: the answer to a POST /v1/jobs; expects 202, a succeeded job and colour in its
  // hierarchy.drc.
  static void expect_coloured_build(const ServerProcess& s, httplib::Client& cli,
                                    const httplib::Result& r) {
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 202) << r->body;
    nlohmann::json job = wait_for_job(s, parse_json(r)["id"]);
    ASSERT_EQ(job["status"], "succeeded") << job.dump();
    auto f = cli.Get("/v1/jobs/" + job["id"].get<std::string>() + "/hierarchy.drc");
    ASSERT_TRUE(f);
    EXPECT_TRUE(has_colour_attributes(f->body));
  }

  std::string sphere_zip() {
    write_checker_sphere(dir_ / "src", 3, 4);
    write_zip(dir_ / "sphere.zip", folder_entries(dir_ / "src"));
    return read_file(dir_ / "sphere.zip");
  }
};

TEST_F(ServerColourTest, ZipAsRawBodyAndAsMeshPartBuildsWithColour) {
  ServerProcess& s = start();
  auto cli = s.client();
  const std::string zip = sphere_zip();
  auto r = cli.Post("/v1/jobs?options=%7B%22points%22%3A2000%7D", zip, "application/zip");
  ASSERT_NO_FATAL_FAILURE(expect_coloured_build(s, cli, r));

  nlohmann::json part = build(zip, "sphere.zip", R"({"points":2100})");
  ASSERT_EQ(part["status"], "succeeded") << part.dump();
  auto g = cli.Get("/v1/jobs/" + part["id"].get<std::string>() + "/hierarchy.drc");
  ASSERT_TRUE(g);
  EXPECT_TRUE(has_colour_attributes(g->body));
}

TEST_F(ServerColourTest, ZipBombAndEscapingEntryFailTheirJobsAsInputFaults) {
  ServerProcess& s = start();
  const std::string obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  write_zip(dir_ / "bomb.zip", {{"p.obj", obj}, {"m.mtl", std::string(64 << 20, ' ')}});
  write_zip(dir_ / "up.zip", {{"p.obj", obj}, {"../m.mtl", "newmtl a\n"}});
  for (const char* name : {"bomb.zip", "up.zip"}) {
    nlohmann::json job = build(read_file(dir_ / name), name, R"({"points":2000})");
    EXPECT_EQ(job["status"], "failed") << name << ": " << job.dump();
    EXPECT_EQ(job["error"]["fault"], "input") << name << ": " << job.dump();
    EXPECT_EQ(job["error"].value("detail", "").find(dir_.string()), std::string::npos) << name;
  }
  auto cli = s.client();
  auto bad = cli.Post("/v1/jobs", std::string("not a zip"), "application/zip");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 422) << bad->body;
}

TEST_F(ServerColourTest, MeshWithItsFilesAsMultipartPartsBuildsWithColour) {
  ServerProcess& s = start();
  auto cli = s.client();
  write_checker_sphere(dir_ / "src", 3, 4);
  const auto part = [&](const char* file) {
    return httplib::MultipartFormData{"files", read_file(dir_ / "src" / file), file,
                                      "application/octet-stream"};
  };
  httplib::MultipartFormDataItems items = {
      {"mesh", read_file(dir_ / "src" / "sphere.obj"), "sphere.obj", "model/obj"},
      part("sphere.mtl"),
      part("checker.png"),
      {"options", R"({"points":2000})", "", ""}};
  auto r = cli.Post("/v1/jobs", items);
  ASSERT_NO_FATAL_FAILURE(expect_coloured_build(s, cli, r));

  // Names that leave the upload, absolute names and duplicates are refused before any job.
  for (const char* bad : {"../checker.png", "/etc/checker.png", "sphere.mtl"}) {
    httplib::MultipartFormDataItems b = {
        {"mesh", read_file(dir_ / "src" / "sphere.obj"), "sphere.obj", "model/obj"},
        part("sphere.mtl"),
        {"files", "x", bad, "application/octet-stream"}};
    auto e = cli.Post("/v1/jobs", b);
    ASSERT_TRUE(e) << bad;
    EXPECT_EQ(e->status, 400) << bad << ": " << e->body;
    EXPECT_EQ(e->get_header_value("Content-Type"), "application/problem+json") << bad;
  }
  // A missing texture fails the job, naming it.
  httplib::MultipartFormDataItems missing = {
      {"mesh", read_file(dir_ / "src" / "sphere.obj"), "sphere.obj", "model/obj"},
      part("sphere.mtl"),
      {"options", R"({"points":2200})", "", ""}};
  auto m = cli.Post("/v1/jobs", missing);
  ASSERT_TRUE(m);
  ASSERT_EQ(m->status, 202) << m->body;
  nlohmann::json failed = wait_for_job(s, parse_json(m)["id"]);
  EXPECT_EQ(failed["status"], "failed") << failed.dump();
  EXPECT_NE(failed["error"].value("detail", "").find("texture 'checker.png' does not exist"),
            std::string::npos)
      << failed.dump();
  EXPECT_TRUE(fs::is_empty(dir_ / "data" / "tmp")) << "uploads left behind";
}

}  // namespace
}  // namespace stipple::test
