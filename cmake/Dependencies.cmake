# Every third-party dependency is looked up here, and every one is a Debian package (scripts/setup.sh installs them).
find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
find_package(OpenEXR 3 REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(JPEG REQUIRED)
find_package(TIFF REQUIRED)
# Metrology scans (X3P, ISO 25178-72): libzip (BSD-3) opens the archive, pugixml (MIT) parses main.xml.
# (through pkg-config: Debian's libzip CMake package also wants the zipcmp, zipmerge and ziptool programs)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(pugixml 1.11 REQUIRED)
# libmd (BSD-3): the MD5 digests X3P files carry.
pkg_check_modules(LIBMD REQUIRED IMPORTED_TARGET libmd)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# Eigen (libeigen3-dev): its unsupported FFT module computes the quilting search's correlations.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# Boost's headers (libboost-dev, BSL-1.0): Boost.Sort's spreadsort orders a tile's triangles by Morton code, and
# Boost.Graph's Boykov-Kolmogorov max flow cuts the seams.
find_package(Boost 1.74 REQUIRED)

# Only the tests need OpenMesh (an independent reader of our outputs) and GoogleTest.
if(GRAIN_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # OpenMesh (Debian's libopenmesh-dev) ships no CMake package; its headers and libraries are found directly.
  find_path(OPENMESH_INCLUDE_DIR OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh REQUIRED)
  find_library(OPENMESH_CORE_LIBRARY NAMES OpenMeshCore REQUIRED)
  add_library(grain_openmesh INTERFACE)
  target_include_directories(grain_openmesh SYSTEM INTERFACE ${OPENMESH_INCLUDE_DIR})
  target_link_libraries(grain_openmesh INTERFACE ${OPENMESH_CORE_LIBRARY})
  target_compile_definitions(grain_openmesh INTERFACE _USE_MATH_DEFINES)
  # GCC 12 at -O1 (the sanitizer build) warns falsely that OpenMesh's VectorT "may be used uninitialized" where
  # std::vector copies it into a property; only the tests that read meshes back with OpenMesh use this target.
  target_compile_options(grain_openmesh INTERFACE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()
if(GRAIN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
