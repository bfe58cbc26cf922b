# The label stage (Miura 2011 §4.1): regions of binned smoothed normals across tiles, merged, framed and split.
grain_add_streaming_library(label
  SOURCES
    src/label.cpp
    src/label_tile.cpp
    src/label_components.cpp
    src/label_frames.cpp
    src/label_write.cpp
    src/label_record.cpp
    src/label_pull.cpp
    src/mask_surfaces.cpp
  PUBLIC_LIBS grain::tile_store
  PRIVATE_LIBS grain::normals grain::io TBB::tbb)
grain_fuzz_coverage(grain_label SOURCES src/label_record.cpp)
