# The grain command: one file per subcommand, thin over the libraries.
add_executable(grain
  main.cpp
  command.cpp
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
  synth_command.cpp
)
target_link_libraries(grain PRIVATE grain::io grain::core CLI11::CLI11 nlohmann_json::nlohmann_json grain_options)
target_link_libraries(grain PRIVATE grain::streaming TBB::tbb)
