#include "grain/core/allocator.hpp"

#include <cstdlib>  // defines __GLIBC__ on glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif
// The restart needs glibc 2.35's huge-page tunable on Linux, and glibc's allocator: a sanitizer's replaces it, so the
// tunable would change nothing and a restart would only start the instrumented program twice.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define GRAIN_OWN_ALLOCATOR 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define GRAIN_OWN_ALLOCATOR 1
#endif
#endif
#if defined(__GLIBC__) && defined(__linux__) && (__GLIBC__ > 2 || __GLIBC_MINOR__ >= 35) && !defined(GRAIN_OWN_ALLOCATOR)
#define GRAIN_HUGE_PAGE_RESTART 1
#include <unistd.h>

#include <fstream>
#include <string>
#endif

namespace grain {

void keep_freed_memory_for_reuse() {
#if defined(__GLIBC__)
  constexpr int kMmapThreshold = 16 << 20;  // a fixed value also stops glibc's own threshold from drifting
  constexpr int kTrimThreshold = 32 << 20;
  mallopt(M_MMAP_THRESHOLD, kMmapThreshold);
  mallopt(M_TRIM_THRESHOLD, kTrimThreshold);
#endif
}

#if defined(GRAIN_HUGE_PAGE_RESTART)
namespace {

constexpr const char* kHugeTunable = "glibc.malloc.hugetlb";

bool kernel_gives_huge_pages_on_request() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  std::getline(in, modes);
  return modes.find("[madvise]") != std::string::npos;
}

}  // namespace
#endif

bool restarts_for_huge_pages() {
#if defined(GRAIN_HUGE_PAGE_RESTART)
  return true;
#else
  return false;
#endif
}

void restart_with_huge_pages(char** argv) {
#if defined(GRAIN_HUGE_PAGE_RESTART)
  const char* opt_out = std::getenv("GRAIN_HUGE_PAGES");
  if (opt_out != nullptr && std::string(opt_out) == "0") return;
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const std::string current = tunables != nullptr ? tunables : "";
  if (current.find(kHugeTunable) != std::string::npos || !kernel_gives_huge_pages_on_request()) return;
  const std::string updated = (current.empty() ? "" : current + ":") + kHugeTunable + "=1";
  if (setenv("GLIBC_TUNABLES", updated.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  // Still here: the new start failed; go on without huge pages, leaving the environment as it was.
  if (tunables != nullptr) {
    setenv("GLIBC_TUNABLES", current.c_str(), 1);
  } else {
    unsetenv("GLIBC_TUNABLES");
  }
#else
  (void)argv;
#endif
}

void set_up_process_allocator(char** argv) {
  restart_with_huge_pages(argv);
  keep_freed_memory_for_reuse();
}

void release_freed_memory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

}  // namespace grain
