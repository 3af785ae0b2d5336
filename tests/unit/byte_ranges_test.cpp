// Range decisions of server/http/byte_ranges.h (RFC 9110 §14).
#include "http/byte_ranges.h"

#include <gtest/gtest.h>

namespace stipple::server::http {
namespace {

TEST(ByteRanges, AbsentOrForeignUnitsOrBadSyntaxSendTheWholeFile) {
  for (const char* h : {"", "items=0-5", "bytes", "bytes=", "bytes=abc", "bytes=5-2", "bytes=-",
                        "bytes=1-2-3", "bytes=0-5,x", "bytes=99999999999999999999-"}) {
    EXPECT_EQ(decide_ranges(h, 1000).outcome, RangeOutcome::Full) << h;
  }
}

TEST(ByteRanges, OneRangeIsClippedToTheFile) {
  RangeResult r = decide_ranges("bytes=0-999999", 33000);
  ASSERT_EQ(r.outcome, RangeOutcome::Partial);
  ASSERT_EQ(r.ranges.size(), 1u);
  EXPECT_EQ(content_range(r.ranges[0], 33000), "bytes 0-32999/33000");
  r = decide_ranges("bytes=5-14", 100);
  EXPECT_EQ(content_range(r.ranges[0], 100), "bytes 5-14/100");
  r = decide_ranges("Bytes = -10", 100);  // case-insensitive unit, optional white space
  ASSERT_EQ(r.outcome, RangeOutcome::Partial);
  EXPECT_EQ(content_range(r.ranges[0], 100), "bytes 90-99/100");
  r = decide_ranges("bytes=-500", 100);  // a suffix longer than the file: all of it
  EXPECT_EQ(content_range(r.ranges[0], 100), "bytes 0-99/100");
  r = decide_ranges("bytes=90-", 100);
  EXPECT_EQ(content_range(r.ranges[0], 100), "bytes 90-99/100");
}

TEST(ByteRanges, CopiesAndOverlapsCoalesceSoTheAnswerNeverExceedsTheFile) {
  std::string h = "bytes=0-32999";
  for (int i = 0; i < 15; ++i) h += ",0-32999";
  RangeResult r = decide_ranges(h, 33000);
  ASSERT_EQ(r.outcome, RangeOutcome::Partial);
  ASSERT_EQ(r.ranges.size(), 1u);
  EXPECT_EQ(r.ranges[0].last, 32999u);
  r = decide_ranges("bytes=50-60,0-9,10-20,55-70", 100);
  ASSERT_EQ(r.ranges.size(), 2u);
  EXPECT_EQ(content_range(r.ranges[0], 100), "bytes 0-20/100");
  EXPECT_EQ(content_range(r.ranges[1], 100), "bytes 50-70/100");
}

TEST(ByteRanges, MoreSpecsThanTheBoundAreIgnored) {
  std::string h = "bytes=0-0";
  for (int i = 1; i < 400; ++i) h += ",0-0";
  EXPECT_EQ(decide_ranges(h, 33000).outcome, RangeOutcome::Full);
  RangeParams p;
  p.max_ranges = 2;
  EXPECT_EQ(decide_ranges("bytes=0-1,4-5", 10, p).outcome, RangeOutcome::Partial);
  EXPECT_EQ(decide_ranges("bytes=0-1,4-5,7-8", 10, p).outcome, RangeOutcome::Full);
}

TEST(ByteRanges, RangesPastTheEndAreUnsatisfiable) {
  EXPECT_EQ(decide_ranges("bytes=100-", 100).outcome, RangeOutcome::Unsatisfiable);
  EXPECT_EQ(decide_ranges("bytes=-0", 100).outcome, RangeOutcome::Unsatisfiable);
  EXPECT_EQ(decide_ranges("bytes=0-5", 0).outcome, RangeOutcome::Unsatisfiable);
  // One satisfiable spec is enough; the others are dropped.
  RangeResult r = decide_ranges("bytes=200-300,10-19", 100);
  ASSERT_EQ(r.outcome, RangeOutcome::Partial);
  ASSERT_EQ(r.ranges.size(), 1u);
  EXPECT_EQ(r.ranges[0].first, 10u);
}

}  // namespace
}  // namespace stipple::server::http
