# The grain command: one file per subcommand, thin over the libraries.
# What the commands share that the tests use too: exit codes and stop signals, the progress display, the stage
# meter, the flags of the options.
add_library(grain_tools_support STATIC
  command.cpp
  option_names.cpp
  progress.cpp
  stage_meter.cpp
)
target_include_directories(grain_tools_support PUBLIC ${PROJECT_SOURCE_DIR})  # as "tools/progress.hpp" in tests
target_link_libraries(grain_tools_support PUBLIC grain::streaming CLI11::CLI11 TBB::tbb PRIVATE grain_options)

add_executable(grain
  main.cpp
  gen_command.cpp
  inspect_command.cpp
  ingest_command.cpp
  export_command.cpp
  normals_command.cpp
  label_command.cpp
  label_options.cpp
  plan_command.cpp
  stage_options.cpp
  apply_command.cpp
  merge_command.cpp
  mesh_check.cpp
  preview_output.cpp
  run_command.cpp
  seam_report.cpp
  slurm_command.cpp
  synth_command.cpp
  quilt_elements_command.cpp
  elements_command.cpp
  mask_command.cpp
)
target_link_libraries(grain PRIVATE grain::io grain::core CLI11::CLI11 nlohmann_json::nlohmann_json grain_options)
target_link_libraries(grain PRIVATE grain::streaming grain_tools_support TBB::tbb)
# Every command file includes CLI11 (header-only and heavy), most nlohmann JSON: parse them once.
target_precompile_headers(grain PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <tbb/global_control.h> <cstdio>
  <filesystem> <functional> <memory> <optional> <string> <vector>)
target_compile_definitions(grain PRIVATE GRAIN_VERSION="${PROJECT_VERSION}")
grain_glue_options(grain)
install(TARGETS grain RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
