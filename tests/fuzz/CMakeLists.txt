# libFuzzer targets, one per reader (clang only). The libraries are built with -fsanitize=fuzzer-no-link (see
# cmake/CompilerOptions.cmake); each target links the fuzzer main.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GRAIN_BUILD_FUZZ needs clang (CC=clang CXX=clang++)")
endif()
function(grain_add_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE grain::io grain_options)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
grain_add_fuzzer(stl_reader_fuzz stl_reader_fuzz.cpp)
grain_add_fuzzer(ply_reader_fuzz ply_reader_fuzz.cpp)
grain_add_fuzzer(obj_reader_fuzz obj_reader_fuzz.cpp)
grain_add_fuzzer(image_reader_fuzz image_reader_fuzz.cpp)
