// Whether this test build runs under AddressSanitizer, with GCC's macro or clang's feature test: the few tests too
// large for the sanitizer suite skip there (they run in the Release suite).
#pragma once

#if defined(__SANITIZE_ADDRESS__)
#define GRAIN_TEST_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GRAIN_TEST_UNDER_ASAN 1
#endif
#endif

namespace grain::test {
#if defined(GRAIN_TEST_UNDER_ASAN)
inline constexpr bool kUnderAddressSanitizer = true;
#else
inline constexpr bool kUnderAddressSanitizer = false;
#endif
}  // namespace grain::test
