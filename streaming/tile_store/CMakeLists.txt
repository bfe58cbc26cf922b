# The tile store: the tile format and codec, the tile cache, the k-d partition, the manifest, the stage records
# (strict JSON), the work folder's paths, whole-file I/O and what every stage's loop over tiles shares. No stage code.
grain_add_streaming_library(tile_store
  SOURCES
    src/tile.cpp
    src/tile_encode.cpp
    src/tile_decode.cpp
    src/tile_file.cpp
    src/tile_cache.cpp
    src/tile_store.cpp
    src/partition.cpp
    src/manifest.cpp
    src/records.cpp
    src/content_hash.cpp
    src/work_folder.cpp
    src/whole_file.cpp
    src/checked_file.cpp
    src/stage_support.cpp
  # records.hpp hands out nlohmann JSON; stage_support.hpp runs tiles in a TBB arena.
  PUBLIC_LIBS grain::core nlohmann_json::nlohmann_json TBB::tbb
  # io for AtomicFile; zstd compresses the streams and zlib's crc32 checks them.
  PRIVATE_LIBS grain::io PkgConfig::ZSTD ZLIB::ZLIB)
grain_fuzz_coverage(grain_tile_store)
