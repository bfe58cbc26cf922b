# The mask stage (`--grain-only`, `--no-grain`, `--mask-fade`): the grained set and each vertex's share of the depth.
grain_add_streaming_library(mask
  SOURCES
    src/mask.cpp
  PUBLIC_LIBS grain::tile_store
  PRIVATE_LIBS grain::label TBB::tbb)
grain_fuzz_coverage(grain_mask)
