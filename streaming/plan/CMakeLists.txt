# The plan stage (Miura 2011 §4.2-4.3): region by region, the overlap band, placement, seam and blend.
grain_add_streaming_library(plan
  SOURCES
    src/plan.cpp
    src/plan_order.cpp
    src/plan_index.cpp
    src/plan_band.cpp
    src/plan_region.cpp
    src/plan_paper.cpp
    src/plan_write.cpp
    src/plan_record.cpp
    src/plan_texture.cpp
  PUBLIC_LIBS grain::label
  PRIVATE_LIBS grain::normals grain::io TBB::tbb)
grain_fuzz_coverage(grain_plan SOURCES src/plan_record.cpp)
