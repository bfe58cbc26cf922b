// Statistics of an indexed triangle mesh for `grain inspect`: size, edge lengths, angles, topology, in bounded
// memory for meshes of 100 M triangles and more.
#pragma once

#include <cstdint>
#include <span>

#include "grain/core/geometry.hpp"
#include "grain/core/mesh_welder.hpp"
#include "grain/core/status.hpp"

namespace grain {

struct MeshAnalysisOptions {
  /// Bytes for the buffer of the edge-counting passes (8 B per triangle side whose smaller vertex id falls in the
  /// pass's range) and for the final step of the exact median. Smaller budgets mean more passes over the
  /// triangles, never different results. At least kMinAnalysisBudgetBytes.
  std::uint64_t memory_budget_bytes = std::uint64_t{256} << 20;
};

inline constexpr std::uint64_t kMinAnalysisBudgetBytes = 64;

/// What analyze_mesh() measures. Lengths in mm, areas in mm², angles in degrees.
///
/// Definitions:
///  - A triangle is degenerate when its area (in double) is zero or two of its vertex ids are equal.
///    Triangles with a repeated id ("collapsed") have no proper edges: they are left out of the edge
///    statistics and of the faces of the Euler characteristic, but their vertices still join components.
///  - Edges are the undirected vertex pairs of the non-collapsed triangles. An edge used by 1 triangle is a
///    boundary edge, by more than 2 a non-manifold edge. An edge is orientation-inconsistent when one of its two
///    directions is used by more than one triangle (so every non-manifold edge is also inconsistent).
///  - Edge lengths are over triangle sides (an interior edge counts once per triangle), of the non-collapsed
///    triangles; the median is the exact lower median (element floor((n - 1) / 2) of the sorted sides).
///  - The smallest angle is over the non-degenerate triangles (0 when there are none).
///  - Components: classes of triangles connected through shared vertices. Boundary loops: connected
///    components of the graph of boundary edges (the number of holes and borders when the boundary is simple).
///  - The bounding box is over all positions (zero when there are none).
struct MeshStatistics {
  std::uint64_t triangle_count = 0;
  std::uint64_t vertex_count = 0;               ///< positions given
  std::uint64_t unreferenced_vertex_count = 0;  ///< positions no triangle uses
  Vec3f bbox_min, bbox_max;
  double total_area_mm2 = 0;
  double edge_length_min_mm = 0, edge_length_median_mm = 0, edge_length_max_mm = 0;
  double smallest_angle_deg = 0;
  std::uint64_t degenerate_triangle_count = 0;
  std::uint64_t collapsed_triangle_count = 0;  ///< degenerate ones with a repeated vertex id
  std::uint64_t edge_count = 0;
  std::uint64_t boundary_edge_count = 0;
  std::uint64_t non_manifold_edge_count = 0;
  std::uint64_t orientation_inconsistent_edge_count = 0;
  std::uint64_t boundary_loop_count = 0;
  std::uint64_t component_count = 0;
  std::uint32_t edge_pass_count = 0;  ///< passes the edge counting took under the budget (for reports)

  /// V - E + F over the referenced vertices, the edges and the non-collapsed triangles: 2 for a closed
  /// sphere-like surface, 1 for a disc, 2 per component for separate closed ones.
  std::int64_t euler_characteristic() const {
    return static_cast<std::int64_t>(vertex_count - unreferenced_vertex_count) - static_cast<std::int64_t>(edge_count) +
           static_cast<std::int64_t>(triangle_count - collapsed_triangle_count);
  }
  bool is_closed_manifold() const {
    return boundary_edge_count == 0 && non_manifold_edge_count == 0 && orientation_inconsistent_edge_count == 0;
  }
};

/// Measures a mesh given as positions and triangles of vertex ids (e.g. from MeshWelder).
///
/// Memory beyond the inputs: 4 B per vertex (union-find, used in turn for components and boundary loops), the
/// edge buffer of at most memory_budget_bytes, and a 512 KiB histogram for the median. Time: one pass over the
/// triangles for the measures, one per edge pass (24 B of edge uses per triangle; a pass that overflows the
/// buffer drops its upper half, so about 24..48 * triangles / budget passes, at least 1), and two to four
/// histogram passes for the median. The edge sort runs on TBB's threads. Deterministic: results depend neither
/// on the budget nor on the thread count.
/// Errors: InvalidArgument (a vertex id out of range, more than kMaxWeldedVertices + 1 positions, a budget below
/// kMinAnalysisBudgetBytes), TooLarge (out of memory, or one edge used by more triangles than the buffer holds).
Result<MeshStatistics> analyze_mesh(std::span<const Vec3f> positions, std::span<const TriangleIds> triangles,
                                    const MeshAnalysisOptions& options = {});

}  // namespace grain
