// The stop signals in a child process: the first SIGTERM or SIGINT only asks to stop (stop_requested, exit code
// 128 + signal for a cancelled stage), the second ends the process at once, as its default action would.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include "tools/command.hpp"

namespace grain::tools {
namespace {

// Runs `body` in a child and returns its wait status.
template <class Body>
int in_child(Body body) {
  const pid_t pid = fork();
  if (pid == 0) {
    body();
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

TEST(StopSignals, TheFirstAsksToStopAndTheSecondEndsTheProcess) {
  for (const int number : {SIGTERM, SIGINT}) {
    const int status = in_child([number] {
      install_stop_handlers();
      if (stop_requested()) _exit(10);
      std::raise(number);  // the handler runs before raise returns
      if (!stop_requested()) _exit(11);
      const Error cancelled{ErrorCode::Cancelled, "stage cancelled"};
      if (exit_code_for(cancelled) != 128 + number) _exit(12);
      if (exit_code_for(Error{ErrorCode::Io, "x"}) != kExitIo) _exit(13);
      std::raise(number);
      _exit(14);  // not reached: the second signal ends the process
    });
    ASSERT_TRUE(WIFSIGNALED(status)) << "exit " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    EXPECT_EQ(WTERMSIG(status), number);
  }
}

TEST(StopSignals, WithoutASignalACancelledStageIsAFailure) {
  const int status = in_child([] {
    install_stop_handlers();
    _exit(exit_code_for(Error{ErrorCode::Cancelled, "cancelled by the caller"}));
  });
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), kExitFailure);
}

}  // namespace
}  // namespace grain::tools
