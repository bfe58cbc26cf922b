// Private to mesh analysis: the edge-counting passes and the exact median selection.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/mesh_welder.hpp"
#include "grain/core/status.hpp"
#include "grain/core/union_find.hpp"

namespace grain::detail {

inline bool is_collapsed(const TriangleIds& t) { return t[0] == t[1] || t[1] == t[2] || t[2] == t[0]; }

/// Length of the side from vertex a to b in double; the one formula for min, max and median.
inline double side_length(std::span<const Vec3f> positions, std::uint32_t a, std::uint32_t b) {
  return norm(vec_cast<double>(positions[b]) - vec_cast<double>(positions[a]));
}

struct EdgeCensus {
  std::uint64_t edges = 0, boundary = 0, non_manifold = 0, inconsistent = 0;
  std::uint32_t passes = 0;
};

/// Counts the undirected edges of the non-collapsed triangles in passes over ranges of (smaller id, larger id),
/// each gathering its edges into a buffer of at most budget_bytes, sorting it and counting runs. The ends of each
/// boundary edge are united in `boundary_graph`. Errors: TooLarge (out of memory, or an edge used by more
/// triangles than the buffer holds).
Result<EdgeCensus> count_edges(std::span<const TriangleIds> triangles, std::uint64_t budget_bytes,
                               UnionFind& boundary_graph);

/// The side length of sorted rank `rank` (0-based) among the sides of the non-collapsed triangles, exactly: radix
/// selection on the bit patterns of the lengths, 16 bits a histogram pass, finishing with nth_element once the
/// candidates fit in budget_bytes. Requires rank < the number of such sides.
Result<double> select_side_length(std::span<const Vec3f> positions, std::span<const TriangleIds> triangles,
                                  std::uint64_t rank, std::uint64_t budget_bytes);

}  // namespace grain::detail
