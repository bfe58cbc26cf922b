// Streaming generators of the demo parts `grain gen part` writes: the paper's 1/8 sphere, a car-interior-like
// panel with fillets and draft walls, and a closed rounded box.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"

namespace grain {

/// Which demo part to make.
///  - Octant: the part x, y, z >= 0 of the sphere of radius 25 mm about the origin (Miura 2011's test part), pole
///    on +z; open, its three quarter-circle arcs form one boundary loop; normals point away from the centre.
///  - Panel: a car-interior-like panel about 151 x 99 x 28 mm: a gently doubly-curved top (sag about 4 mm) over
///    the rectangle |x| <= 68, |y| <= 43, a 5 mm fillet into side walls with draft 3 deg (side y < 0), 5 deg
///    (x > 0), 7 deg (y > 0) and 10 deg (x < 0) against +z, blended around the corners, down to z = 0. Open at
///    the bottom: the rim at z = 0 is its only boundary loop. A height field over the plan, normals upward/outward.
///  - Box: a closed rounded box 60 x 40 x 30 mm centred on the origin with 5 mm edge radius; normals outward.
enum class DemoShape { Octant, Panel, Box };

/// "octant", "panel", "box".
std::string_view demo_shape_name(DemoShape shape);
/// Parses a name of demo_shape_name(); InvalidArgument names the accepted values.
Result<DemoShape> parse_demo_shape(std::string_view name);

struct DemoPartOptions {
  DemoShape shape = DemoShape::Octant;
  /// Target triangle edge length in mm, in [kMinDemoEdgeLengthMm, kMaxDemoEdgeLengthMm].
  double edge_length_mm = 1.0;
};

inline constexpr double kMinDemoEdgeLengthMm = 0.001;
inline constexpr double kMaxDemoEdgeLengthMm = 10.0;

namespace detail {
class DemoStripSource;
}

/// Pulls the triangles of one demo part chunk by chunk, like a mesh reader.
///
/// Contract:
///  - triangle_count() is exact and known at creation, before anything is generated (a binary STL header can be
///    written first); at most 2^32 - 1 (what binary STL can hold), else create() fails with TooLarge.
///  - Triangles are near-equilateral (octant) or near-right-isosceles (panel, box: quad grids of pitch
///    0.93 x edge split along the shorter diagonal), none degenerate, all counter-clockwise seen from outside
///    (open parts: from above/outside). Measured at edges 0.05-2 mm: sides 0.6-1.33 x edge_length_mm (the short
///    ones in the panel's corner fans), smallest angle >= 35 deg (45 deg for the octant; >= 31 deg at 5-10 mm),
///    and the count within 7 % of 4 * area / (sqrt(3) * edge^2), the count of equilateral triangles of that
///    edge (coarser edges round up to relatively more triangles, +30 % at 10 mm).
///  - Every vertex is computed once per row from integer grid indices, so the corners that triangles share
///    (including across patch seams) are bitwise identical: exact welding gives a manifold mesh.
///  - Deterministic: the sequence of triangles does not depend on the chunk sizes asked for.
///  - Memory: O(row length) (two rows of vertices and one strip of triangles), about 1 MB at edge 0.05 mm,
///    whatever the triangle count.
/// Not thread-safe; movable.
class DemoPartGenerator {
 public:
  /// Plans the part. Errors: InvalidArgument (edge length not finite or outside the range), TooLarge (more
  /// triangles than binary STL can count).
  static Result<DemoPartGenerator> create(const DemoPartOptions& options);

  DemoPartGenerator(DemoPartGenerator&&) noexcept;
  DemoPartGenerator& operator=(DemoPartGenerator&&) noexcept;
  ~DemoPartGenerator();

  /// The exact number of triangles the generator yields in total.
  std::uint64_t triangle_count() const;
  /// Triangles handed out so far.
  std::uint64_t generated_count() const { return generated_; }

  /// Fills the front of `out` (not empty) with the next triangles and returns how many: out.size() until fewer
  /// remain, 0 at the end.
  std::size_t generate(std::span<Triangle> out);

 private:
  explicit DemoPartGenerator(std::unique_ptr<detail::DemoStripSource> source);

  std::unique_ptr<detail::DemoStripSource> source_;
  std::vector<Triangle> strip_;  // the current strip; strip_[strip_pos_..] not yet handed out
  std::size_t strip_pos_ = 0;
  std::uint64_t generated_ = 0;
};

}  // namespace grain
