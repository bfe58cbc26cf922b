# The apply stage (displacement by the plan, per tile, resumable) and merge (the displaced tiles as one mesh).
grain_add_streaming_library(apply
  SOURCES
    src/apply.cpp
    src/apply_record.cpp
    src/merge.cpp
    src/merge_check.cpp
    src/seam_edges.cpp
  PUBLIC_LIBS grain::export
  PRIVATE_LIBS grain::plan grain::elements grain::mask grain::label grain::normals grain::io TBB::tbb)
grain_fuzz_coverage(grain_apply SOURCES src/apply_record.cpp)
