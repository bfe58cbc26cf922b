# grain: grain (micro-relief) generation on die surface meshes by 3D image quilting.
cmake_minimum_required(VERSION 3.22)
project(grain VERSION 0.1.0 LANGUAGES C CXX)

option(GRAIN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GRAIN_BUILD_BENCH "Build the Google Benchmark benchmarks" ON)
option(GRAIN_BUILD_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
set(GRAIN_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
if(CMAKE_BUILD_TYPE STREQUAL "Debug" OR GRAIN_SANITIZE)
  set(grain_asserts_default ON)
else()
  set(grain_asserts_default OFF)
endif()
option(GRAIN_ASSERTS "Invariant checks (GRAIN_ASSERT); default on in Debug and sanitizer builds" ${grain_asserts_default})

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(CompilerOptions)
include(Dependencies)

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(streaming)
add_subdirectory(tools)

if(GRAIN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRAIN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(GRAIN_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# The CMake package: cmake --install puts the grain command, the libraries, their headers and grainConfig.cmake
# under the prefix, for find_package(grain) (tested by tests/consumer in scripts/test.sh).
include(CMakePackageConfigHelpers)
get_property(grain_installed_targets GLOBAL PROPERTY GRAIN_INSTALLED_TARGETS)
install(TARGETS ${grain_installed_targets} EXPORT grainTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
set(grain_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/grain)
install(EXPORT grainTargets NAMESPACE grain:: DESTINATION ${grain_cmake_dir})
configure_package_config_file(cmake/grainConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/grainConfig.cmake
  INSTALL_DESTINATION ${grain_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/grainConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/grainConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/grainConfigVersion.cmake
  DESTINATION ${grain_cmake_dir})
