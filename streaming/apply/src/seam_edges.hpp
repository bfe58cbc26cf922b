// The seam_excess measure's view of the mesh: a tile's edges, the input's sharp creases and the vertices within
// kSeamCreaseDistanceMm of them (exact across tiles), and which tile counts an edge that several tiles hold.
#pragma once

#include <tbb/task_arena.h>

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "grain/core/status.hpp"
#include "grain/streaming/progress.hpp"
#include "grain/streaming/tile.hpp"
#include "grain/streaming/tile_store.hpp"

namespace grain::streaming::apply_detail {

/// An edge is a crease when its two triangles' geometric normals differ by more than this.
inline constexpr double kSeamCreaseAngleDeg = 30.0;
/// Edges with an end this close to a crease vertex (shortest path over mesh edges, mm) are left out.
inline constexpr double kSeamCreaseDistanceMm = 0.3;

/// One edge of a tile's own triangles: local refs lo < hi, how many of the tile's triangles have it and the first
/// two of them (second == first when count is 1).
struct TileEdge {
  std::uint32_t lo = 0, hi = 0, count = 0, first = 0, second = 0;
};
/// The edges of `tile`'s triangles, sorted by (lo, hi) (for_each_tile_edge()).
std::vector<TileEdge> tile_edges(const Tile& tile);

/// An edge that other tiles may hold too (it has other than two triangles in one tile): the lowest tile holding it
/// counts it.
struct SharedEdge {
  GlobalVertexId a, b;  ///< a < b
  TileId counting_tile = 0;
};

/// The vertices near a crease of the input, for every tile, and the owners of the shared edges.
/// Memory: 12 B per vertex within kSeamCreaseDistanceMm of a crease, 20 B per shared edge (about the edges on tile
/// borders), 4 B per crease seed.
class CreaseField {
 public:
  /// Whether owned vertex `local` of `tile` is within kSeamCreaseDistanceMm of a crease vertex.
  bool is_near(TileId tile, std::uint32_t local) const;
  /// Whether local vertex `ref` (owned or ghost) of `tile` is near a crease.
  bool is_near(const Tile& tile, std::uint32_t ref) const;
  /// is_near(tile, ref) for every local vertex of `tile`, 1 or 0 (one search per vertex, not per edge end).
  std::vector<std::uint8_t> near_flags(const Tile& tile) const;
  /// Whether `tile` counts edge (a, b): true for an edge held only by it (two triangles there), else whether it is
  /// the lowest tile holding the edge.
  bool counts(TileId tile, const TileEdge& edge, GlobalVertexId a, GlobalVertexId b) const;

  using Distances = std::vector<std::pair<std::uint32_t, double>>;  ///< (owned local, mm), sorted by local
  std::vector<Distances> distances;  ///< per tile
  std::vector<SharedEdge> shared;    ///< sorted by (a, b)
  std::uint64_t crease_edges = 0;    ///< over the whole mesh, each once
  std::uint32_t passes = 0;          ///< relaxation passes until no distance changed
};

struct CreaseFieldOptions {
  ProgressCallback on_progress;      ///< phase "creases" in tiles
  std::function<bool()> is_cancelled;
};

/// Finds the crease edges of the whole mesh in `store` (an edge with two triangles whose geometric normals differ by
/// more than kSeamCreaseAngleDeg; one with three or more triangles, non-manifold, counts as a crease; a border edge
/// does not), their ends (crease vertices) and every vertex within kSeamCreaseDistanceMm of one: a bounded Dijkstra
/// per tile over its own triangles' edges, seeded by its crease vertices and the current distances of its owned and
/// ghost vertices (a ghost's from its owner), repeated over the tiles whose inputs changed until none does. The
/// fixed point is the shortest path (each path's lengths summed from its crease end, in double), so the result does
/// not depend on the tiling, the thread count or the order of the tiles. Edges with two triangles in one tile are
/// taken as that tile's alone (exact for meshes whose edges have at most two triangles).
/// Reads every tile once, then the tiles near creases once per pass (typically 2-3 passes).
/// Errors: those of the store (naming the tile), Cancelled.
Result<CreaseField> find_crease_field(TileStore& store, tbb::task_arena& arena, const CreaseFieldOptions& options);

/// The folder's crease field from crease_field_path() when it holds one of this store's tiles that reads cleanly
/// (magic, version, tile count, sizes and a hash of the bytes); else find_crease_field(), then written there
/// atomically (tasks that find it at once write the same bytes). Errors: those of find_crease_field() and of
/// writing the file.
Result<CreaseField> kept_crease_field(TileStore& store, tbb::task_arena& arena, const CreaseFieldOptions& options);

}  // namespace grain::streaming::apply_detail
