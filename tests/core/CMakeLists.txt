grain_add_test(grain_core_tests
  SOURCES
    status_test.cpp
    geometry_test.cpp
# --- height map (begin)
# --- height map (end)
# --- demo parts and mesh analysis (begin)
# --- demo parts and mesh analysis (end)
  LIBS grain::core)
