grain_add_test(grain_core_tests
  SOURCES
    status_test.cpp
    geometry_test.cpp
# --- height map (begin)
    height_map_test.cpp
    procedural_grain_test.cpp
  # tbb::task_arena in the thread-count test; LIBS/SOURCES values accumulate in grain_add_test's argument parsing.
  LIBS TBB::tbb
  SOURCES
# --- height map (end)
# --- demo parts and mesh analysis (begin)
    demo_parts_test.cpp
    mesh_welder_test.cpp
    mesh_analysis_test.cpp
  # tbb::task_arena in the mesh analysis thread-count test
  LIBS TBB::tbb
# --- demo parts and mesh analysis (end)
  LIBS grain::core)
