add_library(grain_test_support STATIC
  test_paths.cpp
  run_grain.cpp
  mesh_files.cpp
  named_meshes.cpp
)
target_include_directories(grain_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(grain_test_support PUBLIC grain::io grain::core GTest::gtest PRIVATE grain_options)
# Where the tests find the grain executable and the shared data; GRAIN_EXE and GRAIN_SHARED_DATA override both.
target_compile_definitions(grain_test_support PRIVATE
  GRAIN_EXE_PATH="$<TARGET_FILE:grain>" GRAIN_SHARED_DATA_PATH="${GRAIN_SHARED_DATA_DIR}")
add_dependencies(grain_test_support grain)
