// Runs the grain executable as a user would and captures what it prints.
#pragma once

#include <filesystem>
#include <string>

namespace grain::test {

struct CommandOutput {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};

/// `path` in single quotes, for a run_grain command line (test paths hold no single quote).
std::string quoted(const std::filesystem::path& path);

/// Runs `grain ARGS` through the shell (arguments are passed as written; quote paths with quoted()).
CommandOutput run_grain(const std::string& args);

/// Runs `grain ARGS` and keeps only stdout (stderr goes to the test log), e.g. for --json output.
CommandOutput run_grain_stdout(const std::string& args);

/// Runs `grain ARGS` and keeps only stderr (stdout is dropped), e.g. to see what --quiet leaves.
CommandOutput run_grain_stderr(const std::string& args);

}  // namespace grain::test
