#include "grain/core/status.hpp"

#include <gtest/gtest.h>

namespace grain {
namespace {

#if defined(GRAIN_ENABLE_ASSERTS)
constexpr bool kAssertsInThisTest = true;
#else
constexpr bool kAssertsInThisTest = false;
#endif

Result<int> parse_positive(int value) {
  if (value <= 0) return error_in(ErrorCode::InvalidArgument, "value", "must be positive");
  return value;
}

Result<int> doubled_positive(int value) {
  auto parsed = parse_positive(value);
  GRAIN_TRY(parsed);
  return parsed.value() * 2;
}

TEST(Status, DefaultIsOk) { EXPECT_TRUE(Status().ok()); }

TEST(Status, MalformedAtByteNamesFileOffsetAndReason) {
  const Error e = malformed_at_byte("part.stl", 84, "truncated facet");
  EXPECT_EQ(e.code, ErrorCode::Malformed);
  EXPECT_EQ(e.message, "part.stl: byte 84: truncated facet");
}

TEST(Status, MalformedAtLineNamesFileLineAndReason) {
  EXPECT_EQ(malformed_at_line("part.obj", 7, "index 0").message, "part.obj: line 7: index 0");
}

TEST(Result, TryPropagatesTheFirstError) {
  EXPECT_EQ(doubled_positive(4).value(), 8);
  const auto failed = doubled_positive(-1);
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(failed.error().message, "value: must be positive");
}

// The library and this test are built with the same GRAIN_ASSERTS setting; scripts/test.sh checks that Release has
// it off and the sanitizer build on (grain --version).
TEST(Assert, FiresExactlyWhenTheBuildChecksInvariants) {
  EXPECT_EQ(asserts_enabled(), kAssertsInThisTest);
  int evaluated = 0;
  GRAIN_ASSERT(++evaluated > 0);
  EXPECT_EQ(evaluated, asserts_enabled() ? 1 : 0);
  if (asserts_enabled()) {
    EXPECT_DEATH(GRAIN_ASSERT(evaluated < 0), "assertion 'evaluated < 0' failed");
  }
}

}  // namespace
}  // namespace grain
