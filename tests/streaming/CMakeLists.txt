# The tile store on its own: it builds and passes without any stage. The codec tests build hostile files with valid
# checksums, hence zstd and zlib.
grain_add_test(grain_tile_store_tests
  SOURCES
    tile_store/tile_test.cpp
    tile_store/tile_edges_test.cpp
    tile_store/tile_codec_test.cpp
    tile_store/tile_cache_test.cpp
    tile_store/tile_corpus_test.cpp
    tile_store/partition_test.cpp
    tile_store/manifest_test.cpp
  LIBS grain::tile_store PkgConfig::ZSTD ZLIB::ZLIB Threads::Threads)

# The stages: ingest, export, normals (against an in-memory reference), label, plan, apply and merge (OpenMesh reads
# the outputs back), and the progress reports of every stage; TBB for the thread-count runs.
grain_add_test(grain_stage_tests
  SOURCES
    ingest/ingest_test.cpp
    export/export_test.cpp
    normals/normals_test.cpp
    label/label_test.cpp
    label/pull_test.cpp
    mask/mask_test.cpp
    plan/plan_test.cpp
    plan/grain_frame_test.cpp
    plan/several_grains_test.cpp
    apply/apply_test.cpp
    apply/seam_excess_test.cpp
    elements/elements_test.cpp
    progress_test.cpp
  LIBS grain::streaming grain::io grain_test_cli grain_openmesh TBB::tbb
  PCH <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>)
