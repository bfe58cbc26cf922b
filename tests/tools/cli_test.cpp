// Tests of the grain command line as a user runs it: exit codes and messages.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "support/test_paths.hpp"

namespace grain::test {
namespace {

struct CommandOutput {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

CommandOutput run_grain(const std::string& args) {
  const std::string command = grain_executable().string() + " " + args + " 2>&1";
  CommandOutput result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) result.output.append(buffer, n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

TEST(Cli, NoSubcommandIsAUsageError) {
  const auto out = run_grain("");
  EXPECT_NE(out.exit_code, 0);
}

TEST(Cli, VersionPrintsTheVersion) {
  const auto out = run_grain("--version");
  EXPECT_EQ(out.exit_code, 0);
  EXPECT_NE(out.output.find("grain 0.1.0"), std::string::npos);
}

}  // namespace
}  // namespace grain::test
