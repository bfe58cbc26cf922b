# An out-of-tree consumer of the installed grain package: find_package(grain), link the three public targets, and
# run the result (scripts/test.sh configures it against `cmake --install`'s prefix). Not part of grain's own build.
cmake_minimum_required(VERSION 3.22)
project(grain_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(grain 0.1 REQUIRED)
add_executable(grain_consumer consumer.cpp)
target_link_libraries(grain_consumer PRIVATE grain::core grain::io grain::streaming)
