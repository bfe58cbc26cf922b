# Warnings, floating-point determinism and sanitizers for every grain target (through grain_options).
add_library(grain_options INTERFACE)
target_compile_options(grain_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  # No fused multiply-add contraction: the same source gives the same bits on every machine and at any -O level.
  -ffp-contract=off)

# Invariant checks (GRAIN_ASSERT): on in Debug and sanitizer builds, off in Release, whatever else is built.
if(GRAIN_ASSERTS)
  target_compile_definitions(grain_options INTERFACE GRAIN_ENABLE_ASSERTS=1)
endif()

if(GRAIN_SANITIZE)
  target_compile_options(grain_options INTERFACE -fsanitize=${GRAIN_SANITIZE} -fno-omit-frame-pointer
    -fno-sanitize-recover=all)
  target_link_options(grain_options INTERFACE -fsanitize=${GRAIN_SANITIZE})
endif()

# Fuzz builds instrument every library for coverage; the fuzz targets add the libFuzzer main.
if(GRAIN_BUILD_FUZZ)
  target_compile_options(grain_options INTERFACE -fsanitize=fuzzer-no-link)
  target_link_options(grain_options INTERFACE -fsanitize=fuzzer-no-link)
endif()
