#pragma once
// The fixture of the API integration tests (server_api_test, server_uploads_test): a server in
// a temporary directory, meshes written by the test generators, upload-and-wait, problem checks.
#include <gtest/gtest.h>

#include "mesh_generators.h"
#include "raw_client.h"
#include "server_process.h"

namespace stipple::test {

namespace fs = std::filesystem;

class ServerApiTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir("api"); }
  void TearDown() override {
    server_.reset();
    if (!HasFailure()) fs::remove_all(dir_);
  }
  ServerProcess& start(std::vector<std::string> extra = {}) {
    server_ = std::make_unique<ServerProcess>(dir_ / "data", std::move(extra));
    return *server_;
  }
  std::string mesh_file(const TriangleMesh& m, const std::string& name) {
    fs::path p = dir_ / name;
    if (name.ends_with(".obj")) write_obj(m, p);
    if (name.ends_with(".ply")) write_ply_binary(m, p);
    if (name.ends_with(".stl")) write_stl_binary(m, p);
    if (name.ends_with(".off")) write_off(m, p);
    return read_file(p);
  }
  // Uploads and waits; returns the finished job.
  nlohmann::json build(const std::string& mesh, const std::string& name,
                       const std::string& options) {
    auto cli = server_->client();
    auto r = upload(cli, mesh, name, options);
    EXPECT_TRUE(r);
    if (!r) return {};
    EXPECT_TRUE(r->status == 202 || r->status == 200) << r->status << " " << r->body;
    auto job = nlohmann::json::parse(r->body);
    return wait_for_job(*server_, job["id"]);
  }

  fs::path dir_;
  std::unique_ptr<ServerProcess> server_;
};

// GET `url` answers `status` as an application/problem+json whose "status" says the same.
inline void expect_problem(httplib::Client& cli, const std::string& url, int status) {
  auto r = cli.Get(url.c_str());
  ASSERT_TRUE(r) << url;
  EXPECT_EQ(r->status, status) << url << ": " << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json") << url;
  auto j = nlohmann::json::parse(r->body, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << url;
  EXPECT_EQ(j["status"], status) << url;
}

}  // namespace stipple::test
