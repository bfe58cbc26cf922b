// Private parts of TriangleRefiner: the plan of one input triangle (edge splits, 2D frame, grid, output bound)
// and the reusable scratch of the general (lattice + constrained Delaunay) path.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/refine.hpp"
#include "refine_mesh2d.hpp"
#include "refine_optimise.hpp"

namespace grain::detail {

/// Everything decided about one input triangle before any point is made.
struct RefinePlan {
  /// Corners in the triangle's own cyclic order, rotated so that corner 0 -> 1 is the base: the edge with the
  /// most segments (then the longest). Side s runs from corner s to corner s + 1 (mod 3).
  std::array<Vec3f, 3> corner;
  std::array<RefineSide, 3> side;         ///< side s runs from corner s to corner s + 1
  std::array<std::uint32_t, 3> segments;  ///< per side
  std::array<double, 3> side_length_mm;   ///< per side, double from the float corners
  bool collinear = false;                 ///< zero area in double
  // The 2D frame: corner 0 at the origin, corner 1 on +x, corner 2 above (counter-clockwise about the normal).
  Vec3d origin, e1, e2;
  double base_mm = 0, rx_mm = 0, ry_mm = 0;
  double scale = 1;   ///< grid units per mm, a power of two, base_mm * scale in [2^28, 2^29)
  double target_mm = 0;   ///< interior edge target E_t (float rounding and grid margins taken off)
  double lattice_mm = 0;  ///< lattice pitch
  std::uint64_t lattice_bound = 0, layer_bound = 0, repair_bound = 0;
  std::uint64_t boundary_points = 0;  ///< corners and edge points
  std::uint64_t output_bound = 0;     ///< 2 * (lattice + layer + repair) + boundary_points
};

/// A point of one boundary chain of the strip: its position along the base and its float position.
struct ChainPoint {
  double x;
  Vec3f p;
};

/// Scratch of the strip and general paths, reused between triangles.
class RefineWorkspace {
 public:
  /// Appends the strip of the plan's triangle: the base chain (corner 0 to 1) zipped in x order with the upper
  /// chain (corner 0 to 2 to 1). A valid triangulation of a thin triangle, zero-area triangles for a collinear
  /// one. Requires plan.segments[0] >= 2.
  void append_strip(const RefinePlan& plan, std::vector<Triangle>& out);

  /// Triangulates the plan's triangle (not degenerate) and appends the output; false when the grid is too
  /// coarse for it (the caller then makes a strip). steiner_count gets the repair points.
  /// Errors: Internal (the repair left an edge longer than the target, or exceeded its bound).
  Result<bool> triangulate(const RefinePlan& plan, std::vector<Triangle>& out, std::uint64_t& steiner_count);

 private:
  bool insert_boundary(const RefinePlan& plan);
  void make_layer_points(const RefinePlan& plan);
  void make_lattice_points(const RefinePlan& plan);
  bool conflicts(double x, double y, double radius) const;
  void add_to_grid(double x, double y);
  Result<std::uint64_t> repair(const RefinePlan& plan);
  bool is_long(const Mesh2d::Tri& t) const;
  Vec3f to_3d(const RefinePlan& plan, GridPoint p) const;

  Mesh2d mesh_;
  std::vector<Vec3f> position_;  // of the corners and edge points (mesh vertices below first_interior_)
  std::vector<GridPoint> layer_, lattice_;
  std::vector<std::uint32_t> lattice_row_start_;  // index into lattice_ of each row's first point
  // Bucket grid of the layer points (mm coordinates) for the spacing tests.
  std::vector<std::uint32_t> cell_head_, cell_next_;
  std::vector<std::array<double, 2>> cell_point_;
  std::uint32_t cells_x_ = 0, cells_y_ = 0;
  double cell_mm_ = 1;
  std::int64_t target_squared_ = 0;  // (E_t in grid units)^2, floor
  std::vector<std::uint32_t> queue_;
  std::uint32_t first_interior_ = 0;  // vertices below are corners and edge points
  std::vector<ChainPoint> lower_, upper_;
  MeshOptimiser2d optimiser_;
  std::vector<GridPoint> final_points_;
  std::vector<std::array<std::uint32_t, 3>> final_tris_;
};

/// Plans a piece (not collapsed). Errors: TooLarge (longer than 2^18 E).
Result<RefinePlan> plan_refinement(const RefinePiece& piece, double max_edge_length_mm);

/// t as one piece: its edges with their segment counts. Errors: Unsupported (coordinates too large for E).
Result<RefinePiece> whole_piece(const Triangle& t, double max_edge_length_mm);

}  // namespace grain::detail
