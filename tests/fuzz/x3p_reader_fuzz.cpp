// libFuzzer target: the X3P reader on an arbitrary main.xml, wrapped in an archive of 8 x 8 points (mutating a
// whole archive mostly breaks its CRCs; this reaches the XML and the header's rules). It must return a value or an
// Error, never crash, leak or allocate beyond its limits.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "grain/io/height_map_io.hpp"
#include "support/zip_archive.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string archive = grain::test::x3p_around(std::string(reinterpret_cast<const char*>(data), size));
  grain::io::HeightMapReadOptions options;
  options.max_pixels = std::uint64_t{1} << 22;
  const auto bytes = std::span<const std::byte>(reinterpret_cast<const std::byte*>(archive.data()), archive.size());
  const grain::Result<grain::io::LoadedHeightMap> loaded = grain::io::read_height_map(bytes, "fuzz-input", options);
  if (loaded.ok()) {
    volatile float sink = 0.0f;
    for (const float s : loaded.value().map.samples()) sink = sink + s;
  }
  return 0;
}
