// Private to mesh analysis: union-find over vertex ids, the edge-counting passes and the exact median selection.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/mesh_welder.hpp"
#include "grain/core/status.hpp"

namespace grain::detail {

inline bool is_collapsed(const TriangleIds& t) { return t[0] == t[1] || t[1] == t[2] || t[2] == t[0]; }

/// Length of the side from vertex a to b in double; the one formula for min, max and median.
inline double side_length(std::span<const Vec3f> positions, std::uint32_t a, std::uint32_t b) {
  return norm(vec_cast<double>(positions[b]) - vec_cast<double>(positions[a]));
}

/// Union-find over vertex ids (4 B each) with path halving; the smaller root id wins, so the result is the same
/// for any order of unions. Vertices never touched stay "unset" and are neither roots nor members.
class VertexUnionFind {
 public:
  /// Errors: TooLarge when the array cannot be allocated.
  Status init(std::size_t vertex_count);
  void reset();
  void touch(std::uint32_t v) {
    if (parent_[v] == kUnset) parent_[v] = v;
  }
  void unite(std::uint32_t a, std::uint32_t b);
  std::uint64_t root_count() const;
  std::uint64_t unset_count() const;

 private:
  static constexpr std::uint32_t kUnset = 0xFFFFFFFFu;
  std::uint32_t find(std::uint32_t v);
  std::vector<std::uint32_t> parent_;
};

struct EdgeCensus {
  std::uint64_t edges = 0, boundary = 0, non_manifold = 0, inconsistent = 0;
  std::uint32_t passes = 0;
};

/// Counts the undirected edges of the non-collapsed triangles in passes over ranges of (smaller id, larger id),
/// each gathering its edges into a buffer of at most budget_bytes, sorting it and counting runs. The ends of each
/// boundary edge are united in `boundary_graph`. Errors: TooLarge (out of memory, or an edge used by more
/// triangles than the buffer holds).
Result<EdgeCensus> count_edges(std::span<const TriangleIds> triangles, std::uint64_t budget_bytes,
                               VertexUnionFind& boundary_graph);

/// The side length of sorted rank `rank` (0-based) among the sides of the non-collapsed triangles, exactly: radix
/// selection on the bit patterns of the lengths, 16 bits a histogram pass, finishing with nth_element once the
/// candidates fit in budget_bytes. Requires rank < the number of such sides.
Result<double> select_side_length(std::span<const Vec3f> positions, std::span<const TriangleIds> triangles,
                                  std::uint64_t rank, std::uint64_t budget_bytes);

}  // namespace grain::detail
