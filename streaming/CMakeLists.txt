# grain::streaming: the tile store and its on-disk format, the tile cache, ingest, the passes, the planner.
add_library(grain_streaming
  src/stage_support.cpp
  src/tile.cpp
  src/tile_encode.cpp
  src/tile_decode.cpp
  src/tile_file.cpp
  src/tile_cache.cpp
  src/partition.cpp
  src/manifest.cpp
  src/tile_store.cpp
  src/ingest.cpp
  src/ingest_hash.cpp
  src/ingest_files.cpp
  src/ingest_scan.cpp
  src/ingest_distribute.cpp
  src/ingest_tiles.cpp
  src/export.cpp
  src/apply.cpp
  src/apply_record.cpp
  src/merge.cpp
  src/normals.cpp
  src/normals_files.cpp
  src/normals_gather.cpp
  src/normals_kernels.cpp
  src/normals_record.cpp
  src/normals_smooth.cpp
  src/regions.cpp
  src/regions_tile.cpp
  src/regions_label.cpp
  src/regions_frames.cpp
  src/regions_write.cpp
  src/regions_record.cpp
  src/json_record.cpp
  src/plan.cpp
  src/plan_order.cpp
  src/plan_index.cpp
  src/plan_band.cpp
  src/plan_region.cpp
  src/plan_paper.cpp
  src/plan_write.cpp
  src/plan_record.cpp
)
add_library(grain::streaming ALIAS grain_streaming)
target_include_directories(grain_streaming PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Public headers use core's Status and geometry; io (AtomicFile), zstd and zlib (crc32) stay private.
target_link_libraries(grain_streaming PUBLIC grain::core PRIVATE grain::io grain_options PkgConfig::ZSTD ZLIB::ZLIB)
# Ingest and the manifest: JSON and TBB stay private too.
target_link_libraries(grain_streaming PRIVATE nlohmann_json::nlohmann_json TBB::tbb)
