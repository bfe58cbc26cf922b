grain_add_test(grain_core_tests
  SOURCES
    status_test.cpp
    allocator_test.cpp
    lru_cache_test.cpp
    geometry_test.cpp
    height_map_test.cpp
    procedural_grain_test.cpp
    demo_parts_test.cpp
    mesh_welder_test.cpp
    mesh_analysis_test.cpp
    refine_test.cpp
    displacement_test.cpp
    jump_quantiles_test.cpp
    preview_test.cpp
    swatch_test.cpp
    # the quilting core, 2D image quilting (grain synth) and placement; the FFT search and the coarse-to-fine steps
    # through their private headers
    quilting_test.cpp
    image_quilting_test.cpp
    pyramid_search_test.cpp
    placement_test.cpp
    # the Gaussian-sphere bins, the smallest enclosing cone, the union-find and the small-region merge of the label
    # stage
    normal_bins_test.cpp
    pull_direction_test.cpp
    union_find_test.cpp
    id_map_test.cpp
    pair_sort_test.cpp
    direction_cone_test.cpp
    chart_merge_test.cpp
    region_merge_test.cpp
    # the paper's overlap-band loops and loop-tracing seam on local patches
    band_loops_test.cpp
    # mesh quilting (Zhou 2006): the planar synthesis, its merge and distance field through their private headers
    element_quilting_test.cpp
    conformal_map_test.cpp
    surface_quilting_test.cpp
    chart_elements_test.cpp
  # tbb::task_arena in the thread-count tests
  LIBS grain::core TBB::tbb)
