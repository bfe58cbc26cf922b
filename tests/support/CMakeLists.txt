# What the tests share: scratch folders, the shared data, test meshes and mesh files (grain_test_support), and
# running the grain command as a user would (grain_test_cli, which needs the built tool; the tile store's and the
# libraries' tests do without it).
add_library(grain_test_support STATIC
  test_paths.cpp
  mesh_files.cpp
  named_meshes.cpp
)
target_include_directories(grain_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(grain_test_support PUBLIC grain::io grain::core GTest::gtest PRIVATE grain_options)
target_compile_definitions(grain_test_support PRIVATE GRAIN_SHARED_DATA_PATH="${GRAIN_SHARED_DATA_DIR}")

add_library(grain_test_cli STATIC run_grain.cpp)
target_link_libraries(grain_test_cli PUBLIC grain_test_support PRIVATE grain_options)
# Where the tests find the grain executable; GRAIN_EXE overrides it.
target_compile_definitions(grain_test_cli PRIVATE GRAIN_EXE_PATH="$<TARGET_FILE:grain>")
add_dependencies(grain_test_cli grain)
