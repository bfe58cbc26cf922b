// GRAIN_ASSERT: invariant checks for bugs. On where grain is built with GRAIN_ASSERTS (Debug and sanitizer builds
// by default), off in Release; the build sets GRAIN_ENABLE_ASSERTS for grain's own targets only.
#pragma once

namespace grain {
/// Whether grain's libraries were built with GRAIN_ASSERT checks on.
bool asserts_enabled();
}  // namespace grain

namespace grain::detail {
[[noreturn]] void assertion_failed(const char* expression, const char* file, int line);
}

#if defined(GRAIN_ENABLE_ASSERTS)
#define GRAIN_ASSERT(expr) \
  ((expr) ? static_cast<void>(0) : ::grain::detail::assertion_failed(#expr, __FILE__, __LINE__))
#else
#define GRAIN_ASSERT(expr) static_cast<void>(0)
#endif
