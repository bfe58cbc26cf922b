// Refinement of a triangle soup to a target edge length, one input triangle at a time and crack-free without
// communication between the callers (DESIGN.md §2.1, "refinement to a target edge length e").
#pragma once

#include <cstddef>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"

namespace grain {

namespace detail {
class RefineWorkspace;
}

/// Relative safety margin of the per-edge rule: an edge is cut into segments of (double) length at most
/// E * (1 - kRefineRelativeMargin) - 2 * m * 2^-23, m the largest |coordinate| of the edge's two ends, so that the
/// segments are still <= E after their ends are rounded to float.
inline constexpr double kRefineRelativeMargin = 1e-6;

/// The smallest and largest target edge lengths accepted, in mm.
inline constexpr double kMinRefineEdgeLengthMm = 1e-6;
inline constexpr double kMaxRefineEdgeLengthMm = 1e6;

struct RefineOptions {
  /// Target (maximum) edge length E in mm, in [kMinRefineEdgeLengthMm, kMaxRefineEdgeLengthMm].
  double max_edge_length_mm = 0.0;
  /// refine() refuses (TooLarge) an input triangle whose max_output_count() exceeds this; it bounds the scratch
  /// memory of one call (about 100 B per output triangle). At least 1.
  std::uint64_t max_output_triangles_per_input = std::uint64_t{1} << 24;
};

/// Counts of what refine() did, summed over the calls since create() (or reset_statistics()).
struct RefineStatistics {
  std::uint64_t input_count = 0;      ///< triangles given to refine() that succeeded
  std::uint64_t unchanged_count = 0;  ///< returned as they were (all edges already <= E)
  std::uint64_t refined_count = 0;    ///< triangulated from boundary, layer and lattice points
  /// Zero-area inputs (collinear corners) and inputs too thin for the triangle's own 2D grid (about 2^-23 of its
  /// longest edge): returned as a strip between the split edges, zero-area triangles for the collinear ones.
  std::uint64_t degenerate_count = 0;
  std::uint64_t collapsed_count = 0;  ///< inputs with two equal corners: dropped (nothing appended)
  std::uint64_t output_count = 0;     ///< triangles appended
  std::uint64_t steiner_count = 0;    ///< points added by the edge-length repair after the lattice (for reports)
};

/// The number of equal segments the per-edge rule cuts the edge (a, b) into for a target length E:
/// ceil(|b - a| / (E * (1 - kRefineRelativeMargin) - 2 * m * 2^-23)), at least 1, saturated at 2^32 - 1; m is the
/// largest |coordinate| of a and b. Symmetric in a and b, a function of the edge's float values only (-0 = +0).
/// Returns 0 when E is not positive or the coordinates are so large that float points cannot be placed E apart
/// (the margin would eat half of E); refine() reports that as Unsupported. Corners must be finite.
std::uint32_t edge_segment_count(Vec3f a, Vec3f b, double max_edge_length_mm);

/// Point i of n on the edge from a to b (i = 0 gives a, i = n gives b, bitwise). The interior points are computed
/// from the ends in a canonical order (the lexicographically smaller one first, -0 = +0) in double and rounded
/// once to float, so edge_point(a, b, i, n) == edge_point(b, a, n - i, n) bitwise. Requires 0 <= i <= n, n >= 1.
Vec3f edge_point(Vec3f a, Vec3f b, std::uint32_t i, std::uint32_t n);

/// One side of a RefinePiece: the points edge_point(a, b, i, n) for i running from `from` to `to` (either way) on the
/// edge (a, b) that the side lies on: an input edge, or an edge made by split_into_pieces().
struct RefineSide {
  Vec3f a, b;
  std::uint32_t n = 1;  ///< the segment count of the whole edge (a, b)
  std::uint32_t from = 0, to = 1;

  std::uint32_t segments() const { return from < to ? to - from : from - to; }
  /// Point k of the side (k = 0 at `from`, k = segments() at `to`).
  Vec3f point(std::uint32_t k) const { return edge_point(a, b, from < to ? from + k : from - k, n); }
};

/// A part of an input triangle, refined like a whole one: corner s is side s's first point and corner s + 1 its
/// last. A whole triangle is one piece whose sides are its edges.
struct RefinePiece {
  std::array<Vec3f, 3> corner;
  std::array<RefineSide, 3> side;
};

/// Refines triangles one at a time so that every output edge is at most E.
///
/// Contract, for each input triangle t:
///  - Edges: every output edge is <= E, measured in double on the float output. Each input edge (a, b) is cut
///    into edge_segment_count(a, b, E) equal segments at the points edge_point(a, b, i, n), which depend only on
///    that edge; so two triangles sharing an edge, refined independently (any corner order, any machine), produce
///    bitwise identical points and the same segments on it, and the welded output is crack-free.
///  - Tiling: the output triangles tile t: each output triangle is counter-clockwise about t's normal, every
///    interior edge is shared by exactly two of them and every boundary segment belongs to one; their areas sum
///    to t's area (up to the float rounding of the new points).
///  - Unchanged: when all three edges are already <= E (segment count 1 each), t is appended as it is.
///  - Quality: interior points come from a near-equilateral lattice aligned with t's longest edge (the base),
///    whose pitch is the base's segment length so that its first row is the base's layer of equilateral apexes,
///    plus one layer of apex points along the two other sides, connected by a constrained Delaunay
///    triangulation (exact integer predicates on a grid of 2^-28..2^-29 of the longest edge); a repair then
///    splits the Delaunay edges still longer than E (midpoint, or the circumcentre of a larger hole), and an
///    optimiser removes the surplus points near the sides by edge collapses, local Delaunay flips and
///    smoothing that keep every edge within E and never take a triangle below min(25 degrees, its angle
///    before). Measured (tests/core/refine_test.cpp): every output angle >= 20 degrees (21.4 at worst) for
///    inputs whose angles are all >= 30 degrees. Thin inputs (slivers, needles, aspect ratios down to 1e-6):
///    valid output (see Validity), but no angle bound is claimed; the angles at a thin corner cannot be better
///    than that corner.
///  - Count, measured over 4 * area / (sqrt(3) * E^2): 1.06 for random well-shaped triangles 10-100 E across;
///    higher for inputs near 10 E, where the band along the sides dominates (1.21 for a unit-square grid
///    refined to 0.05, 1.36 for the demo box at 5 mm refined to 0.5 mm). estimated_output_count() gives an
///    estimate.
///  - Degenerate inputs: two equal corners -> nothing is appended (the two coincident edges of such a fold cancel
///    out in a welded mesh); collinear distinct corners (zero area), or a triangle thinner than 2^-23 of its
///    longest edge -> a strip of triangles between the split long edge and the two split short edges, zero-area
///    for collinear corners, so the welded output stays watertight. Both are counted in statistics().
///  - Validity: no output triangle is inverted or of zero area unless t is degenerate, or so thin near a needle
///    tip that the float points on its two long edges are closer than a few float ulps (then the strip is kept
///    for conformity and may contain such triangles).
///  - Deterministic: the same bits give the same output bits and order on every machine (double arithmetic in
///    a fixed order, integer predicates, no FMA).
///  - Memory: scratch held by the refiner, O(max_output_count(t)) for the largest t seen, reused between calls
///    (no allocation in steady state). Not thread-safe: use one refiner per thread.
class TriangleRefiner {
 public:
  /// Errors: InvalidArgument (E not finite or outside [kMinRefineEdgeLengthMm, kMaxRefineEdgeLengthMm],
  /// max_output_triangles_per_input of 0).
  static Result<TriangleRefiner> create(const RefineOptions& options);

  TriangleRefiner(TriangleRefiner&&) noexcept;
  TriangleRefiner& operator=(TriangleRefiner&&) noexcept;
  ~TriangleRefiner();

  /// Appends the refined triangles of t to out and returns how many were appended (0 for a collapsed t).
  /// Errors (nothing appended, the refiner stays usable): InvalidArgument (a corner not finite),
  /// Unsupported (coordinates too large for E in float, see edge_segment_count()), TooLarge
  /// (max_output_count(t) above the option's limit, or t longer than 2^18 E), Internal (a broken invariant of
  /// the triangulation, a bug).
  Result<std::size_t> refine(const Triangle& t, std::vector<Triangle>& out);
  /// Appends the refined triangles of one piece (from split_into_pieces()); same contract, the piece's sides
  /// taking the place of t's edges. Errors as refine(t).
  Result<std::size_t> refine(const RefinePiece& piece, std::vector<Triangle>& out);

  /// Cuts t (not collapsed) into pieces whose max_output_count() is at most max_outputs_per_piece, by repeated
  /// bisection of the side with the most segments at its middle edge point, and appends them in a fixed order.
  /// The pieces' sides on t's edges carry t's own edge points, and a side made by a cut is split by the edge rule
  /// of its own ends in both pieces that share it, so refining the pieces one by one is crack-free with t's
  /// neighbours and between the pieces: a big input triangle is refined in bounded memory. Appends one piece
  /// (t whole) when it is small enough, and stops cutting a piece whose sides have one segment each.
  /// Errors: InvalidArgument (a corner not finite), Unsupported (coordinates too large for E).
  Status split_into_pieces(const Triangle& t, std::uint64_t max_outputs_per_piece,
                           std::vector<RefinePiece>& out) const;
  /// max_output_count() of one piece.
  std::uint64_t max_output_count(const RefinePiece& piece) const;

  /// The expected number of output triangles of t: 1 when unchanged, about 4 * area / (sqrt(3) * E^2) plus the
  /// boundary's share for large ones. For sizing estimates; not a bound.
  std::uint64_t estimated_output_count(const Triangle& t) const;
  /// An upper bound on what refine(t) appends (saturated at 2^63); refine() never appends more. Cheap (three
  /// edge rules and a few multiplications), for sizing buffers.
  std::uint64_t max_output_count(const Triangle& t) const;

  double max_edge_length_mm() const { return options_.max_edge_length_mm; }
  const RefineStatistics& statistics() const { return statistics_; }
  void reset_statistics() { statistics_ = {}; }

 private:
  explicit TriangleRefiner(const RefineOptions& options);

  RefineOptions options_;
  RefineStatistics statistics_;
  std::unique_ptr<detail::RefineWorkspace> workspace_;
};

}  // namespace grain
