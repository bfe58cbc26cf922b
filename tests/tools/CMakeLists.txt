grain_add_test(grain_tools_tests
  SOURCES
    cli_test.cpp
  LIBS grain::io)
