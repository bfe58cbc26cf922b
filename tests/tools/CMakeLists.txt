grain_add_test(grain_tools_tests
  SOURCES
    cli_test.cpp
    gen_inspect_test.cpp
    ingest_export_test.cpp
    label_command_test.cpp
    option_names_test.cpp
    plan_command_test.cpp
    run_command_test.cpp
    synth_test.cpp
    quiet_test.cpp
    progress_test.cpp
    stage_meter_test.cpp
    stop_signal_test.cpp
    quilt_elements_test.cpp
  LIBS grain_test_cli grain::io grain_openmesh nlohmann_json::nlohmann_json grain_tools_support
  PCH <nlohmann/json.hpp> <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>)
# The option-name test reads the libraries' sources for the names their messages mark.
target_compile_definitions(grain_tools_tests PRIVATE GRAIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
