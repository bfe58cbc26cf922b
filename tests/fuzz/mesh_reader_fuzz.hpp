// The body shared by the mesh-reader fuzz targets: open the bytes under a name (which guides format detection) and
// read every chunk; any input must end in a clean error or a clean end, never a crash.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "grain/io/mesh_reader.hpp"

inline int fuzz_mesh_reader(const std::uint8_t* data, std::size_t size, const char* name) {
  const auto bytes = std::as_bytes(std::span<const std::uint8_t>(data, size));
  auto reader = grain::io::open_mesh_reader(bytes, name);
  if (!reader.ok()) return 0;
  // A small chunk exercises resuming inside polygons and strips.
  std::vector<grain::Triangle> chunk(7);
  for (;;) {
    auto n = reader.value()->read(chunk);
    if (!n.ok() || n.value() == 0) break;
  }
  return 0;
}
