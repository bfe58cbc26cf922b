# The GoogleTest suite: tests/ mirrors the source tree; tests/support holds named meshes and checkers.
# One executable per layer (core, io, the tile store, the stages, the tools): fewer links and one precompiled header
# each; CTest still runs and names every test on its own (gtest_discover_tests).
# grain_add_test(NAME SOURCES... [LIBS ...] [PCH headers...]) builds one test executable and registers its tests.
function(grain_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;PCH" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE grain_test_support ${ARG_LIBS} grain_options GTest::gtest GTest::gtest_main)
  # What nearly every test file includes, parsed once per executable.
  target_precompile_headers(${name} PRIVATE <gtest/gtest.h> <algorithm> <cmath> <cstdint> <filesystem> <fstream>
    <functional> <map> <memory> <optional> <span> <string> <vector> ${ARG_PCH})
  # Test code is glue around the library calls it checks (cmake/CompilerOptions.cmake): in Release it compiles at -O1,
  # the libraries it tests at the Release flags.
  target_compile_options(${name} PRIVATE $<$<CONFIG:Release>:-O1>)
  grain_glue_options(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# Real meshes and textures made by other people, read in place; tests that use them skip when the folder is absent.
get_filename_component(GRAIN_SHARED_DATA_DIR ${PROJECT_SOURCE_DIR}/../shared/data ABSOLUTE)

add_subdirectory(support)
add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(streaming)
add_subdirectory(tools)

# Whole-program tests in shell, on the Release tree only (each runs grain many times; the sanitizer tree checks the
# same code paths in the GoogleTest suite): grain slurm against a real one-node Slurm cluster the test starts
# (skipped, code 77, without root or Slurm); SIGTERM and SIGKILL at 12 points of a run, each resumed; a full disk
# in every stage (a tmpfs, skipped without root).
if(NOT GRAIN_SANITIZE)
  function(grain_add_script_test name script)
    add_test(NAME ${name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${script} $<TARGET_FILE:grain>)
    set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS whole_program)
  endfunction()
  grain_add_script_test(SlurmCluster.TheJobGraphGivesTheSameBytesAndResumesAfterACancelledTask slurm/slurm_test.sh)
  grain_add_script_test(Signals.TermAndKillInEveryStageResumeToTheSameBytes resilience/kill_resume_test.sh)
  grain_add_script_test(DiskFull.EveryStageExitsFourAndResumesOnceThereIsRoom resilience/disk_full_test.sh)
endif()
