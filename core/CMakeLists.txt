# grain::core: the papers' algorithms on in-memory data; no files.
add_library(grain_core
  src/status.cpp
  src/allocator.cpp
  src/geometry.cpp
  src/height_map.cpp
  src/procedural_grain.cpp
  src/demo_parts.cpp
  src/demo_part_octant.cpp
  src/demo_part_panel.cpp
  src/demo_part_box.cpp
  src/normal_bins.cpp
  src/direction_cone.cpp
  src/union_find.cpp
  src/pair_sort.cpp
  src/chart_merge.cpp
  src/region_merge.cpp
  src/mesh_welder.cpp
  src/mesh_analysis.cpp
  src/mesh_edge_census.cpp
  src/quilting.cpp
  src/quilting_grid_cut.cpp
  src/quilting_graph_cut.cpp
  src/band_topology.cpp
  src/band_loops.cpp
  src/band_seam.cpp
  src/overlap_search.cpp
  src/image_quilting.cpp
  src/pyramid_search.cpp
  src/placement.cpp
  src/refine.cpp
  src/refine_interior.cpp
  src/refine_mesh2d.cpp
  src/refine_optimise.cpp
  src/displacement.cpp
  src/jump_quantiles.cpp
  src/preview.cpp
  src/swatch.cpp
  src/swatch_gen.cpp
  src/element_field.cpp
  src/element_merge.cpp
  src/element_quilting.cpp
  src/conformal_map.cpp
  src/surface_quilting.cpp
  src/chart_elements.cpp
  src/pull_direction.cpp
  src/mask.cpp
)
add_library(grain::core ALIAS grain_core)
set_target_properties(grain_core PROPERTIES EXPORT_NAME core)
target_include_directories(grain_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(grain_core PRIVATE $<BUILD_INTERFACE:grain_options> TBB::tbb)
# Eigen's FFT module (header-only, MPL2) for the quilting search: nothing of it to link or install.
target_link_libraries(grain_core PRIVATE $<BUILD_INTERFACE:Eigen3::Eigen>)
# Boost.Graph (headers only, BSL-1.0) for the seam's max flow (Boykov-Kolmogorov).
target_link_libraries(grain_core PRIVATE $<BUILD_INTERFACE:Boost::headers>)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set_property(GLOBAL APPEND PROPERTY GRAIN_INSTALLED_TARGETS grain_core)
