// The one problem catalogue (proto/errors/problems.h): the mapping of the typed errors, the job
// problem the worker records, the contract document, and no problem type written around it.
#include "errors/problems.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "errors/errors.h"

namespace {

namespace fs = std::filesystem;
using namespace stipple;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Problems, EveryTypeIsListedOnceWithOneTitle) {
  std::set<std::string_view> types;
  for (const ProblemType& t : problems::kAll) {
    EXPECT_TRUE(types.insert(t.type).second) << t.type;
    EXPECT_FALSE(t.title.empty()) << t.type;
    EXPECT_TRUE(t.type.starts_with("/problems/") || t.type == "about:blank") << t.type;
  }
}

TEST(Problems, TypedErrorsMapToOneProblemEach) {
  EXPECT_EQ(problem_for_error(InvalidInput("x")).type, problems::kInvalidMesh.type);
  EXPECT_EQ(problem_for_error(InvalidInput("x"), true).type, problems::kInvalidOptions.type);
  EXPECT_EQ(problem_for_error(Unsupported("x")).type, problems::kUnsupportedFormat.type);
  EXPECT_EQ(problem_for_error(Internal("x")).type, problems::kInternal.type);
  EXPECT_EQ(problem_for_error(std::runtime_error("x")).status, 500);
}

TEST(Problems, ABareStatusMeansItsFirstEntry) {
  EXPECT_EQ(problem_for_status(400).type, problems::kBadRequest.type);
  EXPECT_EQ(problem_for_status(422).type, problems::kInvalidMesh.type);
  EXPECT_EQ(problem_for_status(500).type, problems::kInternal.type);
  EXPECT_EQ(problem_for_status(418).type, "about:blank");
}

TEST(Problems, JobProblemCarriesWhoseFaultItWas) {
  const auto input = nlohmann::json::parse(job_problem_json(problems::kLimitExceeded, "big"));
  EXPECT_EQ(input["type"], "/problems/limit-exceeded");
  EXPECT_EQ(input["status"], 422);
  EXPECT_EQ(input["detail"], "big");
  EXPECT_EQ(input["fault"], "input");
  const auto ours = nlohmann::json::parse(job_problem_json(problems::kInternal, "disk"));
  EXPECT_EQ(ours["title"], "Internal server error");
  EXPECT_EQ(ours["fault"], "internal");
}

// The Problem schema's `type` enum in proto/openapi.yaml names exactly the catalogue.
TEST(Problems, OpenApiDocumentsExactlyTheCatalogue) {
  const std::string yaml = read_text(STIPPLE_OPENAPI);
  const size_t at = yaml.find("enum: [/problems/");
  ASSERT_NE(at, std::string::npos) << "no problem type enum in " << STIPPLE_OPENAPI;
  const size_t end = yaml.find(']', at);
  std::string list = yaml.substr(at + 7, end - at - 7);
  std::set<std::string> documented;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) {
    const size_t b = item.find_first_not_of(" \n\"");
    const size_t e = item.find_last_not_of(" \n\"");
    if (b != std::string::npos) documented.insert(item.substr(b, e - b + 1));
  }
  std::set<std::string> catalogue;
  for (const ProblemType& t : problems::kAll) catalogue.insert(std::string(t.type));
  EXPECT_EQ(documented, catalogue);
}

// No source writes a problem type of its own: every "/problems/..." literal is the catalogue's.
TEST(Problems, NoProblemTypeIsWrittenOutsideTheCatalogue) {
  const fs::path root = STIPPLE_SOURCE_DIR;
  const fs::path catalogue = root / "proto" / "errors" / "problems.h";
  for (const char* room : {"server", "worker", "stores", "proto"}) {
    for (const auto& e : fs::recursive_directory_iterator(root / room)) {
      const std::string ext = e.path().extension().string();
      if (!e.is_regular_file() || (ext != ".cpp" && ext != ".h")) continue;
      if (e.path() == catalogue) continue;
      EXPECT_EQ(read_text(e.path()).find("\"/problems/"), std::string::npos)
          << e.path() << " writes a problem type; use proto/errors/problems.h";
    }
  }
}

}  // namespace
