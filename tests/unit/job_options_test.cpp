#include "job/job_options.h"

#include <gtest/gtest.h>

#include "errors/errors.h"

namespace stipple {
namespace {

TEST(JobOptions, DefaultsWhenEmpty) {
  JobOptions o = job_options_from_json(nlohmann::json::object());
  EXPECT_EQ(o.points, 100000);
  EXPECT_EQ(o.seed, 1u);
  EXPECT_EQ(o.method, "graph");
}

TEST(JobOptions, RoundTripsThroughJson) {
  JobOptions o;
  o.points = 5000;
  o.seed = 42;
  o.method = "simplification";
  o.lossless = true;
  JobOptions back = job_options_from_json(to_json(o));
  EXPECT_EQ(back.points, 5000);
  EXPECT_EQ(back.seed, 42u);
  EXPECT_EQ(back.method, "simplification");
  EXPECT_TRUE(back.lossless);
}

TEST(JobOptions, RelaxationIsOursOrPaperAndWrittenOnlyWhenNotDefault) {
  EXPECT_EQ(job_options_from_json(nlohmann::json::object()).relaxation, "ours");
  EXPECT_EQ(job_options_from_json({{"relaxation", "paper"}}).relaxation, "paper");
  EXPECT_THROW(job_options_from_json({{"relaxation", "fast"}}), InvalidInput);
  EXPECT_THROW(job_options_from_json({{"relaxation", 1}}), InvalidInput);
  JobOptions o;
  EXPECT_FALSE(to_json(o).contains("relaxation"));
  o.relaxation = "paper";
  EXPECT_EQ(job_options_from_json(to_json(o)).relaxation, "paper");
}

TEST(JobOptions, RejectsUnknownField) {
  EXPECT_THROW(job_options_from_json({{"pointz", 10}}), InvalidInput);
}

TEST(JobOptions, RejectsOutOfRangeAndWrongTypes) {
  EXPECT_THROW(job_options_from_json({{"points", 5}}), InvalidInput);
  EXPECT_THROW(job_options_from_json({{"points", -1}}), InvalidInput);
  EXPECT_THROW(job_options_from_json({{"points", 1e30}}), InvalidInput);
  EXPECT_THROW(job_options_from_json({{"points", "many"}}), InvalidInput);
  EXPECT_THROW(job_options_from_json({{"seed", -3}}), InvalidInput);
  EXPECT_THROW(job_options_from_json({{"method", "magic"}}), InvalidInput);
  EXPECT_THROW(job_options_from_json({{"lossless", 1}}), InvalidInput);
  EXPECT_THROW(job_options_from_json(nlohmann::json::array()), InvalidInput);
}

TEST(JobOptions, AcceptsLargestSeed) {
  JobOptions o = job_options_from_json({{"seed", UINT64_MAX}});
  EXPECT_EQ(o.seed, UINT64_MAX);
}

// Issue 10: per-object points and styles of a scene, by object name.
TEST(JobOptions, ObjectsTakePointsAndStylesAndRoundTripOnlyWhenGiven) {
  const JobOptions o = job_options_from_json(nlohmann::json::parse(
      R"({"points": 5000, "objects": {"heart": {"points": 0, "style": "shaded"},
          "shell": {"style": "transparent"}, "lid": {"points": 20000000}}})"));
  ASSERT_EQ(o.objects.size(), 3u);
  EXPECT_EQ(o.objects.at("heart").points, 0);
  EXPECT_EQ(o.objects.at("heart").style, "shaded");
  EXPECT_EQ(o.objects.at("shell").points, -1);
  EXPECT_EQ(o.objects.at("lid").style, "");
  const nlohmann::json j = to_json(o);
  EXPECT_FALSE(j["objects"]["shell"].contains("points"));
  EXPECT_FALSE(j["objects"]["lid"].contains("style"));
  const JobOptions back = job_options_from_json(j);
  EXPECT_EQ(back.objects.at("heart").style, "shaded");
  EXPECT_EQ(back.objects.at("lid").points, 20000000);
  EXPECT_EQ(to_json(back), j);
  EXPECT_FALSE(to_json(JobOptions{}).contains("objects"));  // old jobs keep their bytes
}

std::string refusal(const char* options) {
  try {
    job_options_from_json(nlohmann::json::parse(options));
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "accepted";
}

TEST(JobOptions, ObjectsRefuseBadCountsStylesFieldsAndTotals) {
  EXPECT_NE(refusal(R"({"objects": {"a": {"points": -1}}})").find("object 'a': 'points'"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"objects": {"a": {"points": 20000001}}})").find("[0, 20000000]"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"objects": {"a": {"points": 1.5}}})").find("'points'"), std::string::npos);
  EXPECT_NE(refusal(R"({"objects": {"a": {"style": "glowing"}}})")
                .find("one of stippled, transparent, shaded, hidden"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"objects": {"a": {"colour": 1}}})").find("unknown field 'colour'"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"objects": {"a": 5}})").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(refusal(R"({"objects": ["a"]})").find("object names"), std::string::npos);
  EXPECT_NE(refusal(R"({"objects": {"a": {"points": 15000000}, "b": {"points": 5000001}}})")
                .find("sum to more than 20000000"),
            std::string::npos);
  nlohmann::json many = nlohmann::json::object();
  for (int i = 0; i < 4097; ++i) many[std::to_string(i)] = nlohmann::json::object();
  EXPECT_THROW(job_options_from_json({{"objects", many}}), InvalidInput);
  EXPECT_THROW(job_options_from_json({{"objects", {{std::string(1025, 'x'), {}}}}}), InvalidInput);
}

TEST(JobOptions, ClippedNeverCutsAUtf8Sequence) {
  const std::string name = "a\xC3\xA9\xC3\xA9";  // a, e-acute, e-acute
  EXPECT_EQ(clipped(name, 2), "a...");
  EXPECT_EQ(clipped(name, 3), "a\xC3\xA9...");
  EXPECT_EQ(clipped(name, 10), name);
}

}  // namespace
}  // namespace stipple
