# grain::streaming: the out-of-core pipeline. The tile store (tile format, codec, cache, partition, manifest, records,
# the work folder's paths) is a target of its own that knows no stage; each stage is a folder and a target with its
# public header in include/ and its private files in src/, so one stage can use another only through its header.
# grain_add_streaming_library(NAME SOURCES... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
function(grain_add_streaming_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(grain_${name} ${ARG_SOURCES})
  add_library(grain::${name} ALIAS grain_${name})
  set_target_properties(grain_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(grain_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(grain_${name} PUBLIC ${ARG_PUBLIC_LIBS} PRIVATE $<BUILD_INTERFACE:grain_options>
    ${ARG_PRIVATE_LIBS})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set_property(GLOBAL APPEND PROPERTY GRAIN_INSTALLED_TARGETS grain_${name})
endfunction()

add_subdirectory(tile_store)
add_subdirectory(ingest)
add_subdirectory(normals)
add_subdirectory(label)
add_subdirectory(plan)
add_subdirectory(elements)
add_subdirectory(mask)
add_subdirectory(export)
add_subdirectory(apply)

# Every stage and the tile store, for the tools and for consumers of the installed package.
add_library(grain_streaming INTERFACE)
add_library(grain::streaming ALIAS grain_streaming)
set_target_properties(grain_streaming PROPERTIES EXPORT_NAME streaming)
target_link_libraries(grain_streaming INTERFACE grain::tile_store grain::ingest grain::normals grain::label
  grain::plan grain::elements grain::mask grain::export grain::apply)
set_property(GLOBAL APPEND PROPERTY GRAIN_INSTALLED_TARGETS grain_streaming)
