# Tests of grain::streaming. The codec tests build hostile files with valid checksums, hence zstd and zlib.
grain_add_test(grain_streaming_tests
  SOURCES
    tile_test.cpp
    tile_codec_test.cpp
    tile_cache_test.cpp
    tile_corpus_test.cpp
  LIBS grain::streaming PkgConfig::ZSTD ZLIB::ZLIB Threads::Threads)
# Ingest, the manifest, the partition, the tile store and export (TBB for the thread-count tests).
grain_add_test(grain_ingest_tests
  SOURCES
    partition_test.cpp
    manifest_test.cpp
    ingest_test.cpp
    export_test.cpp
  LIBS grain::streaming grain::io TBB::tbb)
# The normals stage against an in-memory reference (TBB for the thread-count runs; the command test runs grain).
grain_add_test(grain_normals_tests SOURCES normals_test.cpp LIBS grain::streaming grain::io TBB::tbb)
# The label stage (TBB for the thread-count runs).
grain_add_test(grain_regions_tests SOURCES regions_test.cpp LIBS grain::streaming grain::io TBB::tbb)
# The plan stage (TBB for the thread-count runs).
grain_add_test(grain_plan_tests SOURCES plan_test.cpp LIBS grain::streaming grain::io TBB::tbb)
# The apply stage and merge (OpenMesh reads the outputs back; TBB for the thread-count runs).
grain_add_test(grain_apply_tests SOURCES apply_test.cpp LIBS grain::streaming grain::io grain_openmesh TBB::tbb)
# The progress reports of every stage (TBB for the thread counts).
grain_add_test(grain_progress_tests SOURCES progress_test.cpp LIBS grain::streaming grain::io TBB::tbb)
