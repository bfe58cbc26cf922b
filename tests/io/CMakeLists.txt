grain_add_test(grain_io_tests
  SOURCES
    atomic_file_test.cpp
# --- mesh io (begin)
# --- mesh io (end)
# --- height-map io (begin)
# --- height-map io (end)
  LIBS grain::io grain_openmesh)
