# grain::io: one reader and one writer per format, the atomic output file, height-map images.
add_library(grain_io
  src/atomic_file.cpp
  # mesh readers and writers
  src/byte_source.cpp
  src/text_scanner.cpp
  src/mesh_reader.cpp
  src/body_list.cpp
  src/stl_binary_reader.cpp
  src/stl_ascii_reader.cpp
  src/ply_header.cpp
  src/ply_reader.cpp
  src/obj_reader.cpp
  src/stl_writer.cpp
  src/ply_writer.cpp
  src/swatch_io.cpp
  # images: height maps, the preview PNG
  src/height_map_io.cpp
  src/exr_image.cpp
  src/png_image.cpp
  src/png_writer.cpp
  src/jpeg_image.cpp
  src/tiff_image.cpp
  src/x3p_image.cpp
)
add_library(grain::io ALIAS grain_io)
set_target_properties(grain_io PROPERTIES EXPORT_NAME io)
target_include_directories(grain_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(grain_io
  PUBLIC grain::core
  PRIVATE $<BUILD_INTERFACE:grain_options> OpenEXR::OpenEXR PNG::PNG JPEG::JPEG TIFF::TIFF PkgConfig::LIBZIP pugixml::pugixml PkgConfig::LIBMD)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set_property(GLOBAL APPEND PROPERTY GRAIN_INSTALLED_TARGETS grain_io)
grain_fuzz_coverage(grain_io)
