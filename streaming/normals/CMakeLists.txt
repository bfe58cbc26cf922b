# The normals stage: area-weighted vertex normals and Laplacian smoothing passes across tile borders.
grain_add_streaming_library(normals
  SOURCES
    src/normals.cpp
    src/normals_files.cpp
    src/normals_gather.cpp
    src/normals_kernels.cpp
    src/normals_record.cpp
    src/normals_smooth.cpp
  PUBLIC_LIBS grain::tile_store
  PRIVATE_LIBS TBB::tbb)
grain_fuzz_coverage(grain_normals SOURCES src/normals_record.cpp)
