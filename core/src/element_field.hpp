// Private to the element quilting: surface samples of elements and the clamped distance field that Zhou 2006
// §4.2's matching reads (distance from a point to the nearest face, and that face's normal).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/swatch.hpp"

namespace grain::element_detail {

/// A point of an element's surface with the area it stands for and its unit normal.
struct SurfaceSample {
  Vec3d position;
  Vec3d normal;
  double weight = 0;  ///< mm²
};

/// Up to `max_samples` samples of the element's visible surface (its vertices off the base, with a third of the
/// area of their faces off the base each and the area-weighted normal), taken at an even stride and reweighted so
/// they stand for the whole area. Deterministic.
std::vector<SurfaceSample> element_samples(const SwatchElement& element, std::size_t max_samples);

/// The squared distance from p to the triangle (a, b, c).
double point_triangle_distance2(Vec3d p, Vec3d a, Vec3d b, Vec3d c);

/// A box of voxels over [origin, origin + count * step]: per voxel the distance from its centre to the nearest
/// rasterised face, clamped at `clamp_mm`, and that face's normal (8 B per voxel).
class DistanceField {
 public:
  struct Grid {
    Vec3d origin;
    std::array<std::int64_t, 3> count{};
    Vec3d step;
    double clamp_mm = 0;
  };
  /// Every voxel at the clamp distance, normal zero.
  explicit DistanceField(const Grid& grid);

  /// Lowers each voxel within the clamp of triangle (a, b, c) to its distance, with the triangle's unit normal.
  void rasterise(Vec3d a, Vec3d b, Vec3d c, Vec3d normal);
  /// Sets the voxels of the index ranges [lo, hi) (x, y) back to the clamp.
  void clear(std::array<std::int64_t, 2> lo, std::array<std::int64_t, 2> hi);
  /// Lowers each voxel to the one of `block` that lands on it where that one is nearer: block voxel (x, y, z) lands
  /// on (x + at[0], y + at[1], z). Only voxels in the index ranges [lo, hi) (x, y) change. The block must have as
  /// many layers as this field (asserted).
  void combine(const DistanceField& block, std::array<std::int64_t, 2> at, std::array<std::int64_t, 2> lo,
               std::array<std::int64_t, 2> hi);

  struct Hit {
    double distance = 0;  ///< <= clamp
    Vec3d normal;         ///< zero at the clamp
  };
  /// The voxel holding p (nearest centre); outside the box: the clamp.
  Hit at(Vec3d p) const { return at_voxel(voxel_of(p)); }
  /// The index of the voxel holding p (may lie outside the box).
  std::array<std::int64_t, 3> voxel_of(Vec3d p) const;
  /// Voxel v; outside the box: the clamp.
  Hit at_voxel(std::array<std::int64_t, 3> v) const {
    for (int k = 0; k < 3; ++k) {
      if (v[static_cast<std::size_t>(k)] < 0 || v[static_cast<std::size_t>(k)] >= grid_.count[static_cast<std::size_t>(k)]) {
        return {grid_.clamp_mm, {}};
      }
    }
    const Voxel& x = voxels_[static_cast<std::size_t>(index(v[0], v[1], v[2]))];
    return {x.distance, Vec3d{x.normal[0] / 127.0, x.normal[1] / 127.0, x.normal[2] / 127.0}};
  }

  const Grid& grid() const { return grid_; }

 private:
  struct Voxel {
    float distance;
    std::array<std::int8_t, 3> normal;
    std::uint8_t pad = 0;
  };
  std::int64_t index(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return (z * grid_.count[1] + y) * grid_.count[0] + x;
  }
  Grid grid_;
  std::vector<Voxel> voxels_;
};

/// An element's own field: a block of `lattice`'s voxels over the element's faces off the base and the clamp around
/// them (its layers those of the lattice), and the index in the lattice of the block's voxel (0, 0).
struct ElementBlock {
  DistanceField field;
  std::array<std::int64_t, 2> at{};
};
ElementBlock element_block(const SwatchElement& element, const DistanceField::Grid& lattice);

}  // namespace grain::element_detail
