grain_add_test(grain_core_tests
  SOURCES
    status_test.cpp
    geometry_test.cpp
    height_map_test.cpp
    procedural_grain_test.cpp
    demo_parts_test.cpp
    mesh_welder_test.cpp
    mesh_analysis_test.cpp
    refine_test.cpp
  # tbb::task_arena in the thread-count tests
  LIBS grain::core TBB::tbb)
