// GRAIN_ASSERT: invariant checks for bugs, on in Debug builds and in the test suite, off in Release.
#pragma once

namespace grain::detail {
[[noreturn]] void assertion_failed(const char* expression, const char* file, int line);
}

#if !defined(NDEBUG) || defined(GRAIN_ENABLE_ASSERTS)
#define GRAIN_ASSERT(expr) \
  ((expr) ? static_cast<void>(0) : ::grain::detail::assertion_failed(#expr, __FILE__, __LINE__))
#else
#define GRAIN_ASSERT(expr) static_cast<void>(0)
#endif
