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

# Fuzz builds instrument the libraries for coverage (what the fuzzers explore); the fuzz targets add the libFuzzer
# main. Executables (tests, the tool) are left out: the instrumentation costs them compile time and buys nothing.
if(GRAIN_BUILD_FUZZ)
  target_compile_options(grain_options INTERFACE
    $<$<STREQUAL:$<TARGET_PROPERTY:TYPE>,STATIC_LIBRARY>:-fsanitize=fuzzer-no-link>)
  target_link_options(grain_options INTERFACE -fsanitize=fuzzer-no-link)
endif()

# Glue code (the tests and the command line's option handling) compiles at low optimisation where that halves its
# compile time and costs little run time: the tests at -O1 in Release and -O0 in Debug, the tool at -O0 in Debug
# (so in the sanitizer tree). The libraries keep the build type's flags. grain_glue_options(TARGET) applies it.
function(grain_glue_options target)
  target_compile_options(${target} PRIVATE $<$<CONFIG:Debug>:-O0>)
endfunction()
