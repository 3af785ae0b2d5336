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

}  // namespace
}  // namespace stipple
