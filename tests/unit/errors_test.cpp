#include "errors/errors.h"

#include <gtest/gtest.h>

namespace stipple {
namespace {

TEST(Errors, InputFaultsExitTwoAndOurFaultsExitOne) {
  EXPECT_EQ(exit_status(InvalidInput("bad mesh")), 2);
  EXPECT_EQ(exit_status(Unsupported("no such format")), 2);
  EXPECT_EQ(exit_status(Internal("broken invariant")), 1);
  EXPECT_EQ(exit_status(std::runtime_error("anything else")), 1);
}

}  // namespace
}  // namespace stipple
