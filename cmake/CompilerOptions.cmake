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

# Fuzz builds instrument for coverage only the code the fuzz targets explore: the readers (grain_io, the tile
# store, the stages' record files), marked by grain_fuzz_coverage(TARGET [SOURCES ...]). The rest (placement,
# quilting, the stages' work) runs the sanitizer suite too, where the comparison hooks of coverage would only slow it.
if(GRAIN_BUILD_FUZZ)
  target_link_options(grain_options INTERFACE -fsanitize=fuzzer-no-link)
endif()
function(grain_fuzz_coverage target)
  if(NOT GRAIN_BUILD_FUZZ)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  if(ARG_SOURCES)
    set_source_files_properties(${ARG_SOURCES} PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
  else()
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endfunction()

# Glue code (the tests and the command line's option handling) compiles at low optimisation where that halves its
# compile time and costs little run time: the tests at -O1 in Release and -O0 in Debug, the tool at -O0 in Debug
# (so in the sanitizer tree). The libraries keep the build type's flags. grain_glue_options(TARGET) applies it.
function(grain_glue_options target)
  target_compile_options(${target} PRIVATE $<$<CONFIG:Debug>:-O0>)
endfunction()
