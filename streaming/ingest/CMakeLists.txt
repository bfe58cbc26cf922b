# The ingest stage: an input mesh (any reader of io) refined, welded and partitioned into the tile store.
grain_add_streaming_library(ingest
  SOURCES
    src/ingest.cpp
    src/ingest_files.cpp
    src/ingest_scan.cpp
    src/ingest_distribute.cpp
    src/ingest_tiles.cpp
  PUBLIC_LIBS grain::tile_store
  PRIVATE_LIBS grain::io TBB::tbb $<BUILD_INTERFACE:Boost::headers>)
