// libFuzzer target: open_mesh_reader over arbitrary bytes named "fuzz.obj", read every chunk; must never crash.
#include "mesh_reader_fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return fuzz_mesh_reader(data, size, "fuzz.obj");
}
