// restart_with_huge_pages: the new start carries glibc's huge-page tunable beside the user's own, and
// GRAIN_HUGE_PAGES=0 keeps the process as it is. Each case runs in a forked child (a death test), since the
// function replaces the process.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "grain/core/allocator.hpp"

namespace {

bool kernel_mode_is_madvise() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  std::getline(in, modes);
  return modes.find("[madvise]") != std::string::npos;
}

constexpr const char* kUserTunable = "glibc.malloc.check=0";

[[noreturn]] void restart_into_the_reporting_test() {
  setenv("GLIBC_TUNABLES", kUserTunable, 1);
  unsetenv("GRAIN_HUGE_PAGES");
  char self[] = "grain_core_tests";
  char filter[] = "--gtest_filter=HugePages.DISABLED_RestartedChildReportsItsTunables";
  char disabled[] = "--gtest_also_run_disabled_tests";
  char* args[] = {self, filter, disabled, nullptr};
  grain::restart_with_huge_pages(args);
  std::exit(99);  // not restarted
}

[[noreturn]] void opt_out_and_report() {
  setenv("GLIBC_TUNABLES", kUserTunable, 1);
  setenv("GRAIN_HUGE_PAGES", "0", 1);
  char self[] = "grain_core_tests";
  char* args[] = {self, nullptr};
  grain::restart_with_huge_pages(args);
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  std::exit(tunables != nullptr && std::string(tunables) == kUserTunable ? 7 : 8);
}

}  // namespace

// What the restarted test binary runs: exit code 0 when it got both tunables.
TEST(HugePages, DISABLED_RestartedChildReportsItsTunables) {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const std::string expected = std::string(kUserTunable) + ":glibc.malloc.hugetlb=1";
  std::exit(tunables != nullptr && tunables == expected ? 0 : 1);
}

TEST(HugePages, RestartAddsTheTunableAndKeepsTheUsersOwn) {
  if (!grain::restarts_for_huge_pages()) GTEST_SKIP() << "this build does not restart (not glibc, or a sanitizer's)";
  if (!kernel_mode_is_madvise()) GTEST_SKIP() << "the kernel's transparent huge pages are not in mode madvise";
  GTEST_FLAG_SET(death_test_style, "fast");
  EXPECT_EXIT(restart_into_the_reporting_test(), testing::ExitedWithCode(0), "");
}

TEST(HugePages, OptedOutTheProcessGoesOnUnchanged) {
  EXPECT_EXIT(opt_out_and_report(), testing::ExitedWithCode(7), "");
}
