// libFuzzer target: read_swatch over arbitrary bytes named "fuzz.ply" (the base comment of the header, the mesh
// welded and split into elements); must end in a swatch or a clean error, never a crash.
#include <cstddef>
#include <cstdint>
#include <span>

#include "grain/io/swatch_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span<const std::uint8_t>(data, size));
  (void)grain::io::read_swatch(bytes, "fuzz.ply");
  return 0;
}
