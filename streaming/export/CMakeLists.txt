# Export: tiles streamed in tile order into one binary STL or PLY (the store's tiles, or merge's displaced ones).
grain_add_streaming_library(export
  SOURCES
    src/export.cpp
  PUBLIC_LIBS grain::tile_store
  PRIVATE_LIBS grain::io)
