// libFuzzer target: read_height_map on arbitrary bytes (every format behind the magic-byte dispatch) must return a
// value or an Error, never crash, leak or allocate beyond its limits.
#include <cstddef>
#include <cstdint>
#include <span>

#include "grain/io/height_map_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  grain::io::HeightMapReadOptions options;
  // A smaller pixel limit than the default keeps each run within libFuzzer's default 2 GB RSS limit.
  options.max_pixels = std::uint64_t{1} << 22;
  // Exercise the channel-choice and normalisation paths too, driven by the last byte (the first is a magic byte).
  const unsigned last = size > 0 ? data[size - 1] : 0U;
  options.normalize = (last & 1U) != 0;
  if ((last & 6U) == 6U) options.channel = "Z";
  const auto bytes = std::span<const std::byte>(reinterpret_cast<const std::byte*>(data), size);
  const grain::Result<grain::io::LoadedHeightMap> loaded = grain::io::read_height_map(bytes, "fuzz-input", options);
  if (loaded.ok()) {
    // Touch every sample so that sanitizers see reads of uninitialised or out-of-bounds memory.
    volatile float sink = 0.0f;
    for (const float s : loaded.value().map.samples()) sink = sink + s;
  }
  return 0;
}
