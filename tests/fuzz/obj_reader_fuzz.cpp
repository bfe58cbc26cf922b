// libFuzzer target: open_mesh_reader over arbitrary bytes named "fuzz.obj", read every chunk; must never crash.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "grain/io/mesh_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span<const std::uint8_t>(data, size));
  auto reader = grain::io::open_mesh_reader(bytes, "fuzz.obj");
  if (!reader.ok()) return 0;
  // A small chunk exercises resuming inside polygons and strips.
  std::vector<grain::Triangle> chunk(7);
  for (;;) {
    auto n = reader.value()->read(chunk);
    if (!n.ok() || n.value() == 0) break;
  }
  return 0;
}
