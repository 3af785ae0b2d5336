#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "errors/errors.h"
#include "job_json.h"
#include "problem.h"
#include "upload_checks.h"

namespace stipple::server {
namespace {

TEST(HttpProblem, MapsTypedErrorsToStatuses) {
  EXPECT_EQ(problem_from_exception(InvalidInput("bad mesh")).status, 422);
  EXPECT_EQ(problem_from_exception(InvalidInput("bad option"), 400).status, 400);
  EXPECT_EQ(problem_from_exception(Unsupported("fbx")).status, 415);
  EXPECT_EQ(problem_from_exception(Internal("disk")).status, 500);
  EXPECT_EQ(problem_from_exception(std::runtime_error("x")).status, 500);
  EXPECT_EQ(problem_from_exception(HttpProblem(make_problem(404, "no job"))).status, 404);
}

TEST(HttpProblem, InternalErrorsNeverShowServerPaths) {
  for (const Problem& p :
       {problem_from_exception(Internal("/srv/stipple-data/tmp/upload-1: cannot create")),
        problem_from_exception(std::runtime_error("sqlite: unable to open /srv/stipple.db"))}) {
    EXPECT_EQ(p.status, 500);
    EXPECT_EQ(p.detail.find("/srv"), std::string::npos) << p.detail;
    EXPECT_FALSE(p.detail.empty());
  }
}

TEST(HttpProblem, JsonHasTheRfc9457Members) {
  nlohmann::json j = to_json(problem_from_exception(InvalidInput("option 'points' too big"), 400));
  EXPECT_EQ(j["status"], 400);
  EXPECT_EQ(j["type"], "/problems/invalid-options");
  EXPECT_EQ(j["detail"], "option 'points' too big");
  EXPECT_TRUE(j.contains("title"));
}

TEST(UploadChecks, FormatComesFromQueryThenTypeThenFileName) {
  EXPECT_EQ(detect_format("PLY", "model/obj", "a.stl"), "ply");
  EXPECT_EQ(detect_format("", "model/obj", "a.stl"), "obj");
  EXPECT_EQ(detect_format("", "application/octet-stream", "scan.STL"), "stl");
  EXPECT_EQ(detect_format("", "", "x.off"), "off");
  EXPECT_EQ(detect_format("", "model/x-ply; charset=binary", ""), "ply");
}

TEST(UploadChecks, UnknownFormatsAreUnsupported) {
  EXPECT_THROW(detect_format("fbx", "", ""), Unsupported);
  EXPECT_THROW(detect_format("", "image/png", ""), Unsupported);
  EXPECT_THROW(detect_format("", "application/octet-stream", "mesh.fbx"), Unsupported);
  EXPECT_THROW(detect_format("", "", ""), Unsupported);
}

TEST(UploadChecks, RejectsEmptyAndWrongMagic) {
  EXPECT_THROW(check_mesh_magic("obj", "", 0), InvalidInput);
  EXPECT_THROW(check_mesh_magic("ply", "plx\nformat ascii 1.0\n", 20), InvalidInput);
  EXPECT_THROW(check_mesh_magic("off", "3 1 0\n", 6), InvalidInput);
  std::string binary("v 1\0\0\x01", 6);
  EXPECT_THROW(check_mesh_magic("obj", binary, binary.size()), InvalidInput);
  EXPECT_NO_THROW(check_mesh_magic("ply", "ply\nformat ascii 1.0\n", 20));
  EXPECT_NO_THROW(check_mesh_magic("ply", "ply\r\nformat ascii 1.0\n", 21));
  EXPECT_NO_THROW(check_mesh_magic("off", "# comment\n  OFF\n3 1 0\n", 22));
  EXPECT_NO_THROW(check_mesh_magic("obj", "v 0 0 0\n", 8));
  EXPECT_NO_THROW(check_mesh_magic("stl", "solid x\n", 8));
}

TEST(UploadChecks, BinaryStlSizeMustCoverItsTriangleCount) {
  std::string head(84, '\0');
  uint32_t n = 2;
  std::memcpy(head.data() + 80, &n, 4);
  EXPECT_NO_THROW(check_mesh_magic("stl", head, 84 + 100));
  EXPECT_THROW(check_mesh_magic("stl", head, 84 + 99), InvalidInput);
  n = 0x80000000u;
  std::memcpy(head.data() + 80, &n, 4);
  EXPECT_THROW(check_mesh_magic("stl", head, 84 + 100), InvalidInput);
  EXPECT_THROW(check_mesh_magic("stl", "abc", 3), InvalidInput);
}

TEST(JobJson, FailedJobShowsProblemAndFault) {
  queue::JobRecord r;
  r.id = std::string(32, 'a');
  r.status = queue::JobStatus::Failed;
  r.options_json = R"({"points":2000})";
  r.stage = "failed";
  r.created_ms = 1765729520123;
  r.error_json = R"({"status":422,"detail":"x.ply: truncated","fault":"input"})";
  nlohmann::json j = job_to_json(r);
  EXPECT_EQ(j["status"], "failed");
  EXPECT_EQ(j["error"]["fault"], "input");
  EXPECT_EQ(j["options"]["points"], 2000);
  EXPECT_EQ(j["created"], "2025-12-14T16:25:20.123Z");
  EXPECT_TRUE(j["started"].is_null());
  EXPECT_TRUE(j["result"].is_null());
  EXPECT_EQ(j["links"]["self"], "/v1/jobs/" + r.id);
}

TEST(JobJson, SucceededJobLinksItsFiles) {
  queue::JobRecord r;
  r.id = std::string(32, 'b');
  r.status = queue::JobStatus::Succeeded;
  r.options_json = "{}";
  r.result_json = R"({"points":10,"levels":2,"files":{"hierarchy.drc":{"size":5,"sha256":"ab"}}})";
  nlohmann::json j = job_to_json(r);
  EXPECT_EQ(j["result"]["points"], 10);
  EXPECT_EQ(j["links"]["hierarchy.drc"], "/v1/jobs/" + r.id + "/hierarchy.drc");
  EXPECT_FALSE(j["links"].contains("mesh.drc"));
  EXPECT_TRUE(j["error"].is_null());
}

TEST(JobJson, OnlyKnownResultFilesAreServed) {
  EXPECT_TRUE(is_result_file("hierarchy.drc"));
  EXPECT_TRUE(is_result_file("preview.png"));
  EXPECT_FALSE(is_result_file("input.obj"));
  EXPECT_FALSE(is_result_file("../stipple.db"));
}

}  // namespace
}  // namespace stipple::server
