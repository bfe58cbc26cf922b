// run_grain: popen of the grain executable.
#include "support/run_grain.hpp"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>

namespace grain::test {

namespace {

// The built grain executable (GRAIN_EXE overrides it).
std::filesystem::path grain_executable() {
  const char* exe = std::getenv("GRAIN_EXE");
  return exe != nullptr ? std::filesystem::path(exe) : std::filesystem::path(GRAIN_EXE_PATH);
}

CommandOutput run_shell(const std::string& command) {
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
}  // namespace

std::string quoted(const std::filesystem::path& path) {
  std::string out(1, '\'');
  out.append(path.string()).push_back('\'');  // built piecewise: GCC 12 gives a false -Wrestrict on "'" + s + "'"
  return out;
}

CommandOutput run_grain(const std::string& args) {
  return run_shell(grain_executable().string() + " " + args + " 2>&1");
}

CommandOutput run_grain_stdout(const std::string& args) { return run_shell(grain_executable().string() + " " + args); }

CommandOutput run_grain_stderr(const std::string& args) {
  return run_shell(grain_executable().string() + " " + args + " 2>&1 >/dev/null");
}

}  // namespace grain::test
