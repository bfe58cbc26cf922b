// A tile's edge census: every edge of its triangles once, with the triangles that have it, for the stages that
// look at edges (the label stage's borders and creases, apply's seam measure), grouped by group_by_node(): no
// comparison sort over all the sides.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "grain/core/pair_sort.hpp"
#include "grain/streaming/tile.hpp"

namespace grain::streaming {

/// Calls visit(lo, hi, triangles) for every edge of `tile`'s triangles: local refs lo < hi, in ascending (lo, hi)
/// order, with the triangles that have the edge in ascending order (one for an edge on the tile's or the mesh's
/// border, two inside, more where the mesh is non-manifold). Sides whose two ends are one ref are skipped.
/// Memory: 8 B a triangle side and 8 B a vertex while it runs.
template <class Visit>
void for_each_tile_edge(const Tile& tile, Visit&& visit) {
  struct Side {
    std::uint32_t hi;
    std::uint32_t triangle;
  };
  // Sides by their smaller end, each end's ordered by the larger (stable: triangles stay ascending).
  const NodeGroups<Side> sides = group_by_node<Side>(
      tile.vertex_count(),
      [&tile](auto&& emit) {
        for (std::uint32_t t = 0; t < tile.triangle_count(); ++t) {
          const auto& tri = tile.triangles[t];
          for (std::size_t i = 0; i < 3; ++i) {
            const std::uint32_t a = tri[i], b = tri[(i + 1) % 3];
            if (a != b) emit(a < b ? a : b, Side{a < b ? b : a, t});
          }
        }
      },
      [](const Side& x, const Side& y) { return x.hi < y.hi; });
  std::vector<std::uint32_t> triangles;
  for (std::uint32_t lo = 0; lo < tile.vertex_count(); ++lo) {
    for (std::size_t i = sides.begin[lo]; i < sides.begin[lo + 1];) {
      const std::uint32_t hi = sides.items[i].hi;
      triangles.clear();
      for (; i < sides.begin[lo + 1] && sides.items[i].hi == hi; ++i) triangles.push_back(sides.items[i].triangle);
      visit(lo, hi, std::span<const std::uint32_t>(triangles));
    }
  }
}

}  // namespace grain::streaming
