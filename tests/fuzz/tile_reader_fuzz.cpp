// libFuzzer target: decode_tile over arbitrary bytes; must never crash, and what decodes must pass validate().
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "grain/streaming/tile_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span<const std::uint8_t>(data, size));
  auto tile = grain::streaming::decode_tile(bytes, "fuzz.tile");
  if (tile.ok() && !grain::streaming::validate(tile.value()).ok()) std::abort();
  return 0;
}
