// Private to the demo parts: each shape is a sequence of strips (rows of triangles) built from O(row) state.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "grain/core/geometry.hpp"

namespace grain::detail {

/// One demo shape as strips of triangles, produced in a fixed order.
class DemoStripSource {
 public:
  virtual ~DemoStripSource() = default;
  /// Exact total over all strips.
  virtual std::uint64_t triangle_count() const = 0;
  /// Appends the next strip's triangles to `out`; returns false (and appends nothing) after the last strip.
  virtual bool next_strip(std::vector<Triangle>& out) = 0;
};

/// The edge of a square grid cell whose two right-isosceles triangles cover the area of two equilateral triangles
/// of edge `edge_length_mm`: a quad grid of this pitch has about the triangle count of an equilateral mesh.
inline double quad_pitch_for_edge(double edge_length_mm) { return edge_length_mm * std::sqrt(std::sqrt(3.0) / 2.0); }

/// Appends the two triangles of the quad a, b, c, d (counter-clockwise seen from outside), split along its shorter
/// diagonal (a-c on a tie), so cells sheared by a mapping keep their better shape. The choice depends only on the
/// four positions, so it is deterministic.
inline void append_quad(Vec3f a, Vec3f b, Vec3f c, Vec3f d, std::vector<Triangle>& out) {
  const Vec3d ac = vec_cast<double>(c) - vec_cast<double>(a);
  const Vec3d bd = vec_cast<double>(d) - vec_cast<double>(b);
  if (dot(ac, ac) <= dot(bd, bd)) {
    out.push_back(Triangle{{a, b, c}});
    out.push_back(Triangle{{a, c, d}});
  } else {
    out.push_back(Triangle{{a, b, d}});
    out.push_back(Triangle{{b, c, d}});
  }
}

/// Plans a shape for an edge length already validated against the demo range; planning allocates only O(rows)
/// (rows are filled lazily), so a count too large for binary STL can be refused after planning.
std::unique_ptr<DemoStripSource> make_octant_source(double edge_length_mm);
std::unique_ptr<DemoStripSource> make_panel_source(double edge_length_mm);
std::unique_ptr<DemoStripSource> make_box_source(double edge_length_mm);

}  // namespace grain::detail
