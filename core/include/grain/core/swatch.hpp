// A swatch of geometric elements for mesh quilting (Zhou et al. 2006 §3): closed element meshes standing on the
// flat base z = 0, what each element is (footprint, height, closed, height field), and the generated swatches.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/mesh_welder.hpp"
#include "grain/core/status.hpp"

namespace grain {

/// A point or vector of the base plane, in mm.
struct Vec2d {
  double x = 0, y = 0;
  friend constexpr Vec2d operator+(Vec2d a, Vec2d b) { return {a.x + b.x, a.y + b.y}; }
  friend constexpr Vec2d operator-(Vec2d a, Vec2d b) { return {a.x - b.x, a.y - b.y}; }
  friend constexpr Vec2d operator*(Vec2d a, double s) { return {a.x * s, a.y * s}; }
  friend constexpr bool operator==(Vec2d a, Vec2d b) = default;
};

/// One element: an indexed triangle mesh (mm), one connected component of its swatch.
struct SwatchElement {
  std::vector<Vec3f> positions;
  std::vector<TriangleIds> triangles;
};

/// A swatch: its elements over the base rectangle [origin, origin + size] of the plane z = 0 (Zhou 2006 §3: "a
/// swatch is a thin shell of elements over a flat base"). The base is not part of the meshes.
struct Swatch {
  std::vector<SwatchElement> elements;
  Vec2d origin;  ///< lower corner of the base rectangle, mm
  Vec2d size;    ///< extent of the base rectangle, mm; > 0
};

/// What measure_element() finds out about one element. Lengths in mm, areas in mm².
///
/// Definitions:
///  - Bottom faces: those whose three corners lie at z within `base_tolerance_mm` of 0 and whose normal points down.
///  - The footprint: the convex hull of the element's positions projected onto z = 0 (counter-clockwise).
///  - Closed: every edge is used by exactly two triangles, once in each direction (so also consistently oriented).
///  - Height field: single-valued along the base normal: every face that points down is a bottom face, and the
///    up-facing faces project onto the plane with the same total area as the bottom faces (within 1e-6 relative),
///    so no vertical line meets the top twice. Vertical walls are allowed.
struct ElementShape {
  std::uint64_t triangle_count = 0;
  Vec2d centre;                   ///< centroid of the footprint hull
  Vec2d bbox_min, bbox_max;       ///< of the projection
  std::vector<Vec2d> footprint;   ///< convex hull, counter-clockwise, no repeated point
  double footprint_area_mm2 = 0;  ///< area of the hull
  double base_area_mm2 = 0;       ///< area of the bottom faces
  double min_z_mm = 0, height_mm = 0;
  bool is_closed = false;
  bool is_height_field = false;
  bool stands_on_base = false;  ///< the lowest corner is within base_tolerance_mm of z = 0
};

/// Corners within this distance of z = 0 count as lying on the base.
inline constexpr double kBaseToleranceMm = 1e-4;

/// Whether `face` of `element` lies on the base: its three corners within `base_tolerance_mm` of z = 0.
bool is_base_face(const SwatchElement& element, const TriangleIds& face, double base_tolerance_mm = kBaseToleranceMm);

/// Measures one element (see ElementShape). O(triangles log triangles); no error: an empty element gives zeros.
ElementShape measure_element(const SwatchElement& element, double base_tolerance_mm = kBaseToleranceMm);

/// The convex hull of points (Andrew's monotone chain), counter-clockwise from the lowest-leftmost point,
/// collinear points dropped. Fewer than 3 distinct points give those points.
std::vector<Vec2d> convex_hull(std::vector<Vec2d> points);
/// Signed area of a polygon (positive counter-clockwise).
double polygon_area(std::span<const Vec2d> polygon);
/// Whether two convex counter-clockwise polygons overlap by more than touching (separating axis test with a
/// margin: they count as apart when a separating line leaves at least `clearance_mm` between them, so a positive
/// clearance also reports near misses).
bool convex_polygons_overlap(std::span<const Vec2d> a, std::span<const Vec2d> b, double clearance_mm = 0.0);
/// The gap between two convex counter-clockwise polygons along the best separating edge normal of either: the
/// distance between them when they are apart (exact when the nearest features are an edge and a vertex), negative
/// (minus the least penetration along those normals) when they overlap. Empty polygons are infinitely far apart.
double convex_polygon_gap(std::span<const Vec2d> a, std::span<const Vec2d> b);
/// Whether p lies inside or on a convex counter-clockwise polygon.
bool convex_polygon_contains(std::span<const Vec2d> polygon, Vec2d p);

/// Splits a welded mesh into its connected components (triangles joined through shared vertices), each an element
/// with its own compact vertex ids, in the order of their first triangle; the base rectangle is the bounding
/// rectangle of the projection. Errors: InvalidArgument when the mesh has no triangles.
Result<Swatch> swatch_from_mesh(const WeldedMesh& mesh);

/// The spacing of a swatch's elements: sqrt(base area / element count), mm.
double element_spacing_mm(const Swatch& swatch);
/// `element` moved by `by` in the base plane (each coordinate computed in double, rounded once to float).
SwatchElement translated_element(const SwatchElement& element, Vec2d by);

// --- generated swatches (`grain gen swatch`) -------------------------------------------------------------------------

/// Which elements make_swatch() draws.
enum class SwatchKind {
  Studs,     ///< round flat-topped studs with a rounded edge on a jittered square lattice
  Domes,     ///< spherical caps on a jittered hexagonal lattice
  Hex,       ///< flat-topped hexagonal cells with chamfered edges on a hexagonal lattice, narrow grooves between
  Knurl,     ///< four-sided pyramids (diamond knurl) on a lattice turned 45 degrees
  Stitches,  ///< elongated rounded stitches in rows, each slanted like a sewn seam
};

/// "studs" / "domes" / "hex" / "knurl" / "stitches".
std::string_view swatch_kind_name(SwatchKind kind);
/// The kind named `name`, or nullopt.
std::optional<SwatchKind> parse_swatch_kind(std::string_view name);

/// Parameters of a generated swatch. All lengths in mm.
struct SwatchOptions {
  SwatchKind kind = SwatchKind::Studs;
  double pitch_mm = 2.0;    ///< lattice spacing of the elements, > 0
  double jitter = 0.25;     ///< irregularity in [0, 0.5]: position, size, height and angle scatter, as a fraction
  std::uint64_t seed = 1;   ///< every seed gives another, reproducible swatch
  Vec2d size{};             ///< base rectangle; 0 (default) is 12 pitches square
  double height_mm = 0.0;   ///< element height; 0 (default) is pitch / 5
};

/// Makes a swatch of elements on the base [0, size]: every element a closed, consistently oriented height field
/// standing on z = 0, its footprint wholly inside the base rectangle and apart from every other element's (a gap
/// of at least pitch / 20). The same options give the same elements, bit for bit.
/// Errors: InvalidArgument (pitch, jitter, size or height out of range, or a base smaller than 2 pitches, or
/// more than 10^6 elements).
Result<Swatch> make_swatch(const SwatchOptions& options);

/// The swatch as one welded mesh (elements in order), e.g. for writing.
WeldedMesh swatch_mesh(const Swatch& swatch);

}  // namespace grain
