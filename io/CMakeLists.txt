# grain::io: one reader and one writer per format, the atomic output file, height-map images.
add_library(grain_io)
add_library(grain::io ALIAS grain_io)
target_include_directories(grain_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grain_io PUBLIC grain::core PRIVATE grain_options)

# --- mesh io (begin)
target_sources(grain_io PRIVATE
  src/atomic_file.cpp
)
# --- mesh io (end)

# --- height-map io (begin)
# --- height-map io (end)
