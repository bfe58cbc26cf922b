// Tests of the grain command line as a user runs it: exit codes and messages.
#include <gtest/gtest.h>

#include <string>

#include "support/run_grain.hpp"

namespace grain::test {
namespace {

TEST(Cli, NoSubcommandIsAUsageError) {
  const auto out = run_grain("");
  EXPECT_NE(out.exit_code, 0);
  EXPECT_NE(out.output.find("subcommand"), std::string::npos);
}

TEST(Cli, VersionPrintsTheVersion) {
  const auto out = run_grain("--version");
  EXPECT_EQ(out.exit_code, 0);
  EXPECT_NE(out.output.find("grain 0.1.0"), std::string::npos);
#if defined(GRAIN_ENABLE_ASSERTS)
  EXPECT_NE(out.output.find("(asserts on)"), std::string::npos) << out.output;
#else
  EXPECT_NE(out.output.find("(asserts off)"), std::string::npos) << out.output;
#endif
}

TEST(Cli, HelpListsTheSubcommands) {
  const auto out = run_grain("--help");
  EXPECT_EQ(out.exit_code, 0);
  EXPECT_NE(out.output.find("gen"), std::string::npos);
  EXPECT_NE(out.output.find("inspect"), std::string::npos);
}

TEST(Cli, UnknownOptionIsAUsageError) {
  const auto out = run_grain("inspect --no-such-option x.stl");
  EXPECT_NE(out.exit_code, 0);
}

}  // namespace
}  // namespace grain::test
