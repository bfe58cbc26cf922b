// A tile's edge census: every edge of its triangles once, with the triangles that have it, for the stages that
// look at edges (the label stage's borders and creases, apply's seam measure). A counting sort by the smaller end,
// then a few insertion steps per vertex: no comparison sort over all the sides.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "grain/streaming/tile.hpp"

namespace grain::streaming {

/// Calls visit(lo, hi, triangles) for every edge of `tile`'s triangles: local refs lo < hi, in ascending (lo, hi)
/// order, with the triangles that have the edge in ascending order (one for an edge on the tile's or the mesh's
/// border, two inside, more where the mesh is non-manifold). Sides whose two ends are one ref are skipped.
/// Memory: 8 B a triangle side and 4 B a vertex while it runs.
template <class Visit>
void for_each_tile_edge(const Tile& tile, Visit&& visit) {
  struct Side {
    std::uint32_t hi;
    std::uint32_t triangle;
  };
  const std::uint32_t vertices = tile.vertex_count();
  std::vector<std::uint32_t> begin(std::size_t{vertices} + 1, 0);
  const auto each_side = [&tile](auto&& body) {
    for (std::uint32_t t = 0; t < tile.triangle_count(); ++t) {
      const auto& tri = tile.triangles[t];
      for (std::size_t i = 0; i < 3; ++i) {
        const std::uint32_t a = tri[i], b = tri[(i + 1) % 3];
        if (a != b) body(a < b ? a : b, a < b ? b : a, t);
      }
    }
  };
  each_side([&](std::uint32_t lo, std::uint32_t, std::uint32_t) { ++begin[std::size_t{lo} + 1]; });
  for (std::uint32_t v = 0; v < vertices; ++v) begin[v + 1] += begin[v];
  std::vector<Side> sides(begin.back());
  {
    std::vector<std::uint32_t> cursor(begin.begin(), begin.end() - 1);
    each_side([&](std::uint32_t lo, std::uint32_t hi, std::uint32_t t) { sides[cursor[lo]++] = {hi, t}; });
  }
  std::vector<std::uint32_t> triangles;
  for (std::uint32_t lo = 0; lo < vertices; ++lo) {
    Side* first = sides.data() + begin[lo];
    Side* last = sides.data() + begin[lo + 1];
    for (Side* i = first + 1; i < last; ++i) {  // stable by hi: a vertex has a few edges, triangles stay ascending
      const Side x = *i;
      Side* j = i;
      for (; j > first && (j - 1)->hi > x.hi; --j) *j = *(j - 1);
      *j = x;
    }
    for (Side* i = first; i < last;) {
      triangles.clear();
      Side* j = i;
      for (; j < last && j->hi == i->hi; ++j) triangles.push_back(j->triangle);
      visit(lo, i->hi, std::span<const std::uint32_t>(triangles));
      i = j;
    }
  }
}

}  // namespace grain::streaming
