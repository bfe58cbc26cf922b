// The tile edge census against a sort of every triangle side: the same edges in the same order, with the same
// triangles, on random tiles whose triangles share edges any number of times and repeat refs.
#include "grain/streaming/tile_edges.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <tuple>

#include "tile_samples.hpp"

namespace grain::streaming {
namespace {

struct CensusEdge {
  std::uint32_t lo, hi;
  std::vector<std::uint32_t> triangles;
  friend bool operator==(const CensusEdge&, const CensusEdge&) = default;
};

std::vector<CensusEdge> sorted_census(const Tile& tile) {
  std::vector<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>> sides;
  for (std::uint32_t t = 0; t < tile.triangle_count(); ++t) {
    for (std::size_t i = 0; i < 3; ++i) {
      const std::uint32_t a = tile.triangles[t][i], b = tile.triangles[t][(i + 1) % 3];
      if (a != b) sides.emplace_back(std::min(a, b), std::max(a, b), t);
    }
  }
  std::sort(sides.begin(), sides.end());
  std::vector<CensusEdge> out;
  for (const auto& [lo, hi, t] : sides) {
    if (out.empty() || out.back().lo != lo || out.back().hi != hi) out.push_back({lo, hi, {}});
    out.back().triangles.push_back(t);
  }
  return out;
}

TEST(TileEdges, EveryEdgeOnceInOrderWithItsTrianglesAscending) {
  for (const std::uint32_t seed : {1u, 2u, 3u, 4u}) {
    // Few vertices for many triangles: edges with one, two and many triangles, and sides with one ref twice.
    const Tile tile = test::random_tile(3, 6 * seed, 3, 40 * seed, seed);
    std::vector<CensusEdge> census;
    for_each_tile_edge(tile, [&](std::uint32_t lo, std::uint32_t hi, std::span<const std::uint32_t> triangles) {
      census.push_back({lo, hi, {triangles.begin(), triangles.end()}});
    });
    EXPECT_EQ(census, sorted_census(tile)) << "seed " << seed;
  }
  Tile empty;
  std::size_t calls = 0;
  for_each_tile_edge(empty, [&](std::uint32_t, std::uint32_t, std::span<const std::uint32_t>) { ++calls; });
  EXPECT_EQ(calls, 0u);
}

}  // namespace
}  // namespace grain::streaming
