// The 2D constrained Delaunay triangulation behind TriangleRefiner: integer coordinates, exact predicates,
// incremental insertion with Lawson flips; the domain's boundary edges are the only constraints.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace grain::detail {

/// A point on the refiner's integer grid. |x|, |y| <= 2^30 so that orient2d fits int64 and in_circle int128.
struct GridPoint {
  std::int64_t x = 0, y = 0;
};

__extension__ using Int128 = __int128;  // GCC and Clang; the in-circle determinant needs 125 bits

inline constexpr std::int64_t kMaxGridCoordinate = std::int64_t{1} << 30;

/// Twice the signed area of (a, b, c): > 0 counter-clockwise, exact.
inline std::int64_t orient2d(GridPoint a, GridPoint b, GridPoint c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

/// True when d lies strictly inside the circle through the counter-clockwise triangle (a, b, c); exact.
inline bool in_circle(GridPoint a, GridPoint b, GridPoint c, GridPoint d) {
  const std::int64_t adx = a.x - d.x, ady = a.y - d.y;
  const std::int64_t bdx = b.x - d.x, bdy = b.y - d.y;
  const std::int64_t cdx = c.x - d.x, cdy = c.y - d.y;
  const std::int64_t alift = adx * adx + ady * ady;
  const std::int64_t blift = bdx * bdx + bdy * bdy;
  const std::int64_t clift = cdx * cdx + cdy * cdy;
  const Int128 det = static_cast<Int128>(alift) * (bdx * cdy - cdx * bdy) +
                       static_cast<Int128>(blift) * (cdx * ady - adx * cdy) +
                       static_cast<Int128>(clift) * (adx * bdy - bdx * ady);
  return det > 0;
}

/// A triangulation of a simple polygon whose edges are the constraints (neighbour kNone), kept constrained
/// Delaunay by flips. Triangles are counter-clockwise; edge i of a triangle runs from v[i] to v[(i + 1) % 3] and
/// nb[i] is the triangle across it. Scratch arrays keep their capacity between reset() calls.
class Mesh2d {
 public:
  static constexpr std::uint32_t kNone = 0xFFFFFFFFu;

  struct Tri {
    std::array<std::uint32_t, 3> v;
    std::array<std::uint32_t, 3> nb;
  };

  enum class InsertOutcome { Inserted, Duplicate, OnBoundary, Outside };

  /// Starts over with the single counter-clockwise triangle (a, b, c), vertices 0, 1, 2. Requires
  /// orient2d(a, b, c) > 0.
  void reset(GridPoint a, GridPoint b, GridPoint c);

  std::uint32_t add_vertex(GridPoint p);
  /// Removes the last vertex added; only for one that no triangle uses (after a refused insertion).
  void pop_vertex();
  std::uint32_t vertex_count() const { return static_cast<std::uint32_t>(points_.size()); }
  GridPoint point(std::uint32_t v) const { return points_[v]; }
  const std::vector<Tri>& triangles() const { return tris_; }
  /// A triangle incident to vertex v (a start for walks).
  std::uint32_t triangle_of(std::uint32_t v) const { return vertex_tri_[v]; }

  /// Splits the boundary edge running from a to b (interior on its left) at the new vertex w and restores the
  /// Delaunay property. Returns false, changing nothing, when the two new triangles would not both be
  /// counter-clockwise (w too far off the edge for this grid) or when (a, b) is not a boundary edge.
  bool split_boundary_edge(std::uint32_t a, std::uint32_t b, std::uint32_t w);

  /// Inserts the new vertex w (already added) inside the domain, walking from triangle `hint`. Duplicate: w has
  /// the position of an existing vertex; OnBoundary / Outside: w is on or beyond a constraint. In those cases
  /// nothing changes and w stays unused.
  InsertOutcome insert_interior(std::uint32_t w, std::uint32_t hint);

  /// Triangles created or changed since the last clear_touched() (may repeat), for the edge-length repair.
  const std::vector<std::uint32_t>& touched() const { return touched_; }
  void clear_touched() { touched_.clear(); }

 private:
  std::uint32_t new_triangle();
  void set_triangle(std::uint32_t t, std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t n0,
                    std::uint32_t n1, std::uint32_t n2);
  void replace_neighbour(std::uint32_t t, std::uint32_t old_nb, std::uint32_t new_nb);
  /// The triangle containing w: its index, and the edge w lies on (-1 inside, 3 + i at vertex i). kNone if the
  /// walk leaves the domain.
  std::uint32_t locate(GridPoint p, std::uint32_t hint, int& where);
  void split_inside(std::uint32_t t, std::uint32_t w);
  void split_interior_edge(std::uint32_t t, int edge, std::uint32_t w);
  /// Lawson flips from the stacked triangles, each with the new vertex at v[0] and edge 1 to test.
  void legalize();

  std::vector<GridPoint> points_;
  std::vector<std::uint32_t> vertex_tri_;
  std::vector<Tri> tris_;
  std::vector<std::uint32_t> stack_;

  std::vector<std::uint32_t> touched_;
};

}  // namespace grain::detail
