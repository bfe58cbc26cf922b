// Named sample tiles for the streaming tests: a random tile with every kind of stream, and a tiny one.
#pragma once

#include <random>

#include "grain/streaming/tile.hpp"

namespace grain::streaming::test {

/// A valid tile with `owned` owned vertices, `ghost_count` ghosts and `triangle_count` triangles whose refs are random,
/// positions in its box, and one stream of each type: vertex vec3f/float32, triangle uint32/int32, a sparse stream.
inline Tile random_tile(TileId id, std::uint32_t owned, std::uint32_t ghost_count, std::uint32_t triangle_count,
                        std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(0.0f, 10.0f);
  const auto point = [&] { return Vec3f{coord(rng), coord(rng), coord(rng)}; };
  Tile tile;
  tile.id = id;
  tile.bounds_min = {0.0f, 0.0f, 0.0f};
  tile.bounds_max = {10.0f, 10.0f, 10.0f};
  for (std::uint32_t i = 0; i < owned; ++i) tile.owned_positions.push_back(point());
  for (std::uint32_t g = 0; g < ghost_count; ++g) {
    tile.ghosts.push_back({id + 1 + g % 3, g * 7 + 1});  // distinct (owner, local) pairs, never the tile itself
    tile.ghost_positions.push_back(point());
  }
  const std::uint32_t vertices = owned + ghost_count;
  std::uniform_int_distribution<std::uint32_t> ref(0, vertices == 0 ? 0 : vertices - 1);
  for (std::uint32_t t = 0; t < triangle_count; ++t) tile.triangles.push_back({ref(rng), ref(rng), ref(rng)});

  std::vector<Vec3f> normals(owned);
  std::vector<float> curvature(owned);
  for (std::uint32_t i = 0; i < owned; ++i) {
    normals[i] = normalized(point() - Vec3f{5.0f, 5.0f, 5.0f});
    curvature[i] = coord(rng) - 5.0f;
  }
  if (owned > 0) curvature[0] = -0.0f;  // a round trip must keep the sign of zero
  std::vector<std::uint32_t> region(triangle_count);
  std::vector<std::int32_t> flags(triangle_count);
  for (std::uint32_t t = 0; t < triangle_count; ++t) {
    region[t] = static_cast<std::uint32_t>(rng() % 40);
    flags[t] = static_cast<std::int32_t>(rng() % 5) - 2;
  }
  std::vector<IndexedFloat> overrides;
  for (std::uint32_t i = 0; i < owned; i += 3) overrides.push_back({i, coord(rng) / 10.0f});
  tile.set_vertex_attribute("normal", std::move(normals));
  tile.set_vertex_attribute("curvature", std::move(curvature));
  tile.set_triangle_attribute("region", std::move(region));
  tile.set_triangle_attribute("flags", std::move(flags));
  tile.set_sparse_vertex_attribute("height_override", std::move(overrides));
  return tile;
}

/// A small valid tile (5 owned, 2 ghosts, 4 triangles, all stream kinds) whose encoding is a few hundred bytes, for
/// tests that try every truncation or every flipped byte.
inline Tile tiny_tile() { return random_tile(12, 5, 2, 4, 7); }

}  // namespace grain::streaming::test
