// The last step of the general refinement path: removing the surplus points that the boundary layer and the
// repair leave near the sides, by edge collapses and smoothing that keep every edge within the target.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "refine_mesh2d.hpp"

namespace grain::detail {

/// Shrinks a triangulation on the refiner's grid towards the equilateral count without breaking its contract:
/// the fixed vertices (corners and edge points, the first `fixed_count`) never move, every edge stays at most
/// sqrt(target_squared) grid units, every triangle stays counter-clockwise, and the smallest angle of the
/// triangles an operation changes never drops below min(kOptimiseMinAngleDeg, their smallest angle before).
///
/// Operations, in a fixed order (deterministic): collapses of the shortest edges that have a free end (into the
/// midpoint, or into the fixed end), then one smoothing sweep that moves each free vertex to the mean of its
/// neighbours when that raises the smallest angle around it; repeated a few rounds.
class MeshOptimiser2d {
 public:
  void run(std::vector<GridPoint>& points, std::uint32_t fixed_count, std::vector<std::array<std::uint32_t, 3>>& tris,
           std::int64_t target_squared);

  /// Vertices removed by the last run().
  std::uint64_t removed_count() const { return removed_; }

 private:
  bool try_collapse(std::uint32_t keep, std::uint32_t gone, GridPoint p);
  bool keeps_manifold(std::uint32_t keep, std::uint32_t gone);
  bool try_smooth(std::uint32_t v);
  /// Flips edge k of t when it is not locally Delaunay (and the new edge is short enough); returns the other
  /// triangle of the flip, or kNone.
  std::uint32_t try_flip(std::uint32_t t, int k);
  void add_short_edges(std::uint32_t t);
  void mark_dirty(std::uint32_t v);
  void collapse_round();
  void flip_changed();
  void smooth_dirty();
  void compact(std::vector<GridPoint>& points, std::vector<std::array<std::uint32_t, 3>>& tris);
  bool is_fixed(std::uint32_t v) const { return v < fixed_count_; }

  std::vector<GridPoint> pts_;
  std::vector<std::array<std::uint32_t, 3>> tris_;
  std::vector<std::uint8_t> tri_alive_;
  std::vector<std::vector<std::uint32_t>> incident_;  // triangles of each vertex
  std::vector<std::uint8_t> vertex_alive_;
  std::uint32_t fixed_count_ = 0;
  std::int64_t target_squared_ = 0;
  std::uint64_t removed_ = 0;
  // Scratch.
  std::vector<std::array<std::uint64_t, 2>> edges_;  // (squared length, a << 32 | b)
  std::vector<std::uint32_t> ring_a_, ring_b_, changed_, remap_, flip_stack_, dirty_;
  std::vector<std::uint8_t> dirty_mark_;
};

/// Smallest angle, in degrees, below which the optimiser never takes a triangle that was better.
inline constexpr double kOptimiseMinAngleDeg = 25.0;

}  // namespace grain::detail
