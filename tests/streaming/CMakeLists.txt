# Tests of grain::streaming. The codec tests build hostile files with valid checksums, hence zstd and zlib.
grain_add_test(grain_streaming_tests
  SOURCES
    tile_test.cpp
    tile_codec_test.cpp
    tile_cache_test.cpp
    tile_corpus_test.cpp
  LIBS grain::streaming PkgConfig::ZSTD ZLIB::ZLIB Threads::Threads)
