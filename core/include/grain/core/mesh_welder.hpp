// Exact (or tolerance) welding of a triangle soup into an indexed mesh, streaming, in flat arrays.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"

namespace grain {

/// The three vertex ids of a triangle, in its corner order.
using TriangleIds = std::array<std::uint32_t, 3>;

/// The most vertices a welded mesh may have: ids are uint32 and 0xFFFFFFFF marks an empty hash slot.
inline constexpr std::uint32_t kMaxWeldedVertices = 0xFFFFFFFEu;

struct MeshWelderOptions {
  /// 0: exact welding, corners with bitwise-equal coordinates are one vertex (-0.0 and +0.0 count as equal).
  /// > 0: corners whose coordinates round to the same point of the lattice tolerance_mm * Z^3 (round half away
  /// from zero, per coordinate, in double) are one vertex. This is snapping, not a distance test: corners closer
  /// than the tolerance can stay apart when they straddle a lattice cell border, and corners up to
  /// sqrt(3) * tolerance apart can merge. Must be 0 or in [1e-9, 1e3] mm.
  double tolerance_mm = 0.0;
  /// Refuse (TooLarge) a mesh with more vertices than this; at most kMaxWeldedVertices. Lower it to bound memory.
  std::uint32_t max_vertex_count = kMaxWeldedVertices;
};

/// The welded mesh: positions by vertex id, triangles as vertex ids.
struct WeldedMesh {
  std::vector<Vec3f> positions;
  std::vector<TriangleIds> triangles;
};

/// Assigns vertex ids to the corners of a triangle soup fed in chunks, in first-seen order.
///
/// Contract:
///  - Vertex ids are 0, 1, 2, ... in the order the corners are first seen; a vertex keeps the position of the
///    first corner that created it (with a tolerance, later corners are not moved onto it in the input, only
///    referenced). Triangles keep their order and corner order, degenerate ones included.
///  - Corners must be finite (the mesh readers guarantee it); a NaN corner is a bug (asserted in debug builds).
///  - Memory: 12 B per vertex (positions) + 12 B per triangle (ids) + a hash table of 4 B slots at a load of at
///    most 0.7 (4 / 0.7..8 / 0.7 B per vertex); growth rehashes only the slot array, reading keys back from the
///    positions. The arrays grow by doubling, so reserve() when the counts are known avoids the transient copies.
///  - Errors are sticky: after a failed add() the welder returns the same error from every later add().
///  - Not thread-safe. Deterministic: the same soup in any chunking gives the same ids.
class MeshWelder {
 public:
  /// Errors: InvalidArgument (tolerance out of range or max_vertex_count above kMaxWeldedVertices).
  static Result<MeshWelder> create(const MeshWelderOptions& options = {});

  /// Reserves room for about this many triangles (and half as many vertices, the ratio of a closed surface).
  /// Errors: TooLarge when the memory cannot be had.
  Status reserve(std::uint64_t triangle_count);

  /// Welds `triangles` onto the mesh so far. Errors: TooLarge (more than max_vertex_count vertices, or out of
  /// memory); the triangle that failed and those after it are not added (vertices made by its first corners
  /// stay), and the welder stays failed.
  Status add(std::span<const Triangle> triangles);

  std::uint32_t vertex_count() const { return static_cast<std::uint32_t>(positions_.size()); }
  std::uint64_t triangle_count() const { return triangles_.size(); }
  /// Corners that reused an existing vertex: 3 * triangle_count() - vertex_count() (a 12-triangle cube: 28).
  /// (After a failed add() the failed triangle's new vertices count against it, never below 0.)
  std::uint64_t merged_corner_count() const {
    const std::uint64_t corners = 3 * std::uint64_t{triangles_.size()};
    return corners > positions_.size() ? corners - positions_.size() : 0;
  }

  std::span<const Vec3f> positions() const { return positions_; }
  std::span<const TriangleIds> triangles() const { return triangles_; }
  /// Bytes held by the arrays and the hash table (capacities).
  std::uint64_t memory_bytes() const;

  /// Moves the mesh out and frees the hash table; the welder is empty afterwards and can weld anew.
  WeldedMesh release();

 private:
  explicit MeshWelder(const MeshWelderOptions& options) : options_(options) {}

  std::uint64_t hash_of(Vec3f p) const;
  bool same_key(Vec3f a, Vec3f b) const;
  Status ensure_table();
  Status grow_table();
  Result<std::uint32_t> vertex_for(Vec3f p, std::uint64_t hash);

  MeshWelderOptions options_;
  std::vector<Vec3f> positions_;
  std::vector<TriangleIds> triangles_;
  std::vector<std::uint32_t> slots_;  // vertex id or kEmptySlot; size a power of two
  Status failure_;
};

}  // namespace grain
