# The elements stage (mesh quilting, Zhou 2006, over the die): between plan and apply.
grain_add_streaming_library(elements
  SOURCES
    src/elements.cpp
    src/element_files.cpp
  PUBLIC_LIBS grain::plan
  PRIVATE_LIBS grain::io TBB::tbb)
grain_fuzz_coverage(grain_elements SOURCES src/element_files.cpp)
