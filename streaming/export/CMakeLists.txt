# Export: tiles streamed in tile order into one binary STL or PLY (the store's tiles, or merge's displaced ones).
grain_add_streaming_library(export
  SOURCES
    src/export.cpp
  PUBLIC_LIBS grain::tile_store
  # normals: the name of the stage that makes the normal streams, for the message when they are missing
  PRIVATE_LIBS grain::normals grain::io)
