// Mesh quilting on curved surfaces (Zhou 2006 §5): local patches of the base mesh grown breadth-first to an area,
// flattened by the discrete conformal map with a free boundary (Desbrun et al. 2002, equal to Lévy's LSCM), shrunk
// where their area distortion is too large, and the embedding of points given over the flattened patch as
// (base triangle, barycentric coordinates, height) in the shell over the surface.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/mesh_welder.hpp"
#include "grain/core/status.hpp"
#include "grain/core/swatch.hpp"

namespace grain {

/// An indexed triangle mesh in double precision (mm): a patch, or the base mesh patches are grown on.
struct SurfaceMesh {
  std::vector<Vec3d> positions;
  std::vector<TriangleIds> triangles;
};

/// The flattening of a patch: a parameter point per vertex, scaled so the patch keeps its area (sum of parameter
/// areas = sum of surface areas).
struct ConformalMap {
  std::vector<Vec2d> uv;
  /// Per triangle: max(s, 1/s) - 1, s = (parameter area / surface area) of the triangle, both as fractions of the
  /// patch's totals; 0 where the map keeps the triangle's share of the area.
  std::vector<double> area_distortion;
  double max_area_distortion = 0;
  std::uint32_t flipped_triangles = 0;  ///< triangles whose parameter area is not positive
};

/// The discrete conformal map of a patch with a free boundary (Desbrun, Meyer & Alliez 2002 §3, in the least-squares
/// form of Lévy et al. 2002): the piecewise-linear map closest to satisfying the Cauchy-Riemann equations on every
/// triangle, two boundary vertices far apart pinned, solved by sparse Cholesky (Eigen) on the normal equations.
/// Preconditions for a meaningful map: the patch is a connected topological disc; degenerate triangles are skipped.
/// Errors: InvalidArgument (no triangle, no boundary, an id out of range), Internal (the solver failed).
Result<ConformalMap> conformal_map(const SurfaceMesh& patch);

/// Edge neighbours of every triangle (kNoTriangle where an edge is on the boundary or non-manifold).
inline constexpr std::uint32_t kNoTriangle = 0xFFFFFFFFu;
std::vector<std::array<std::uint32_t, 3>> triangle_neighbours(const SurfaceMesh& mesh);

struct PatchOptions {
  double max_area_mm2 = 100;         ///< Zhou 2006 §5: the patch grows breadth-first up to this area; > 0
  double max_area_distortion = 0.05; ///< shrink (drop the last-grown rings) until every triangle is within; > 0
  std::uint32_t min_triangles = 1;   ///< a patch never shrinks below this (then it is returned as it is)
};

/// A patch: base triangles in breadth-first order from the seed, its own mesh and its flattening.
struct SurfacePatch {
  std::vector<std::uint32_t> triangles;   ///< ids in the base mesh
  std::vector<std::uint32_t> vertices;    ///< base vertex of each patch vertex
  SurfaceMesh mesh;                       ///< the patch with compact vertex ids
  ConformalMap map;
  double area_mm2 = 0;
  std::uint32_t shrink_steps = 0;         ///< flattenings after the first, to find the size within the bound
};

/// Grows a patch from `seed` across edge neighbours, skipping triangles where `is_taken` is set (may be empty),
/// until adding the next triangle would pass max_area_mm2, and flattens it; when a triangle's area distortion is above
/// the bound, a triangle flips or it is not a disc, keeps the longest prefix of the growth order that fits (found by
/// bisection to a 64th of the order; the smallest, min_triangles, when none does).
/// Errors: InvalidArgument (seed out of range or taken, bad options); those of conformal_map.
Result<SurfacePatch> grow_patch(const SurfaceMesh& base, std::span<const std::array<std::uint32_t, 3>> neighbours,
                                std::uint32_t seed, std::span<const std::uint8_t> is_taken, const PatchOptions& options);

/// Finds, for points of a patch's parameter plane, the patch triangle under them, and embeds them in the shell over
/// the surface: the surface point at the same barycentric coordinates, moved `height` along the interpolated vertex
/// normal (Zhou 2006 §5: vertices stored as base triangle, barycentric coordinates, height).
class PatchEmbedding {
 public:
  /// `normals`: unit vertex normals of the patch's vertices (as many as patch.mesh.positions).
  PatchEmbedding(const SurfacePatch& patch, std::span<const Vec3d> normals);

  struct Location {
    std::uint32_t triangle = 0;        ///< index into the patch's triangles
    std::array<double, 3> barycentric{};
  };
  /// The patch triangle whose parameter image holds p, or nullopt outside the patch.
  std::optional<Location> locate(Vec2d p) const;
  /// The shell point over parameter point p at `height` mm, or nullopt outside the patch.
  std::optional<Vec3d> embed(Vec2d p, double height) const;
  /// The shell point over a located parameter point at `height` mm.
  Vec3d embed(const Location& at, double height) const;

 private:
  const SurfacePatch& patch_;
  std::span<const Vec3d> normals_;
  Vec2d lo_{};
  double cell_ = 1;
  std::int64_t nx_ = 1, ny_ = 1;
  std::vector<std::vector<std::uint32_t>> buckets_;
};

}  // namespace grain
