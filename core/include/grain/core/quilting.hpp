// The pieces of image quilting that 2D synthesis (`grain synth`) and the 3D planner share: a seeded generator,
// tolerance selection among candidate errors, the minimum-error cut (a pixel-grid DP and a general graph form) and
// blend weights by distance to the seam (Efros & Freeman 2001 §2; Miura et al. 2011 §4.3).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "grain/core/status.hpp"

namespace grain::quilting {

// --- seeded choice -------------------------------------------------------------------------------------------------

/// A small deterministic generator (SplitMix64): the same seed gives the same numbers on every platform and thread
/// count (std::uniform_int_distribution is implementation-defined, so it is not used).
class QuiltRng {
 public:
  explicit QuiltRng(std::uint64_t seed) : state_(seed) {}
  /// An independent generator for item `stream` (a block, a region) of a run seeded with `seed`; use one per item so
  /// the numbers an item draws do not depend on the order or thread in which items run.
  static QuiltRng for_stream(std::uint64_t seed, std::uint64_t stream);
  /// The next 64 random bits.
  std::uint64_t next();
  /// Uniform in [0, n), unbiased (modulo with rejection). Precondition n > 0 (asserted).
  std::uint64_t uniform_below(std::uint64_t n);

 private:
  std::uint64_t state_;
};

/// What select_within_tolerance chose.
struct ToleranceChoice {
  std::size_t index = 0;            ///< position of the chosen candidate in the span
  std::size_t candidate_count = 0;  ///< how many candidates were within the threshold
  double best_error = 0.0;          ///< the smallest finite error
  double threshold = 0.0;           ///< (1 + tolerance) * best_error
};

/// Efros & Freeman's selection: uniformly at random among the candidates i with errors[i] <= (1 + tolerance) * best,
/// best the smallest finite error. Candidates are counted in span order, so the choice depends only on the errors,
/// their order and the generator's state (one uniform_below call). Non-finite errors mark unusable candidates and
/// are never chosen. Returns nullopt when no error is finite (an empty span included).
/// Preconditions: tolerance finite and >= 0; finite errors >= 0 (asserted). O(n), no allocation.
std::optional<ToleranceChoice> select_within_tolerance(std::span<const double> errors, double tolerance,
                                                       QuiltRng& rng);

// --- minimum-error cut on a pixel grid -----------------------------------------------------------------------------

/// A row-major grid of per-pixel errors (e.g. (old - new)^2 over a block): `width * height` values, all finite, >= 0.
struct ErrorGrid {
  std::span<const double> errors;
  std::int32_t width = 0;
  std::int32_t height = 0;
  double at(std::int32_t x, std::int32_t y) const {
    return errors[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)];
  }
};

/// Efros & Freeman's vertical minimum-error boundary: the 8-connected top-to-bottom path through columns
/// [0, band_width) of `grid` (one pixel per row, consecutive rows differ by at most one column) with the least summed
/// error, found by dynamic programming. Returns the path's column for each row (size grid.height). Ties go to the
/// smaller column, so the path is deterministic. Preconditions: 1 <= band_width <= grid.width, grid.height >= 1.
std::vector<std::int32_t> vertical_min_error_path(ErrorGrid grid, std::int32_t band_width);

/// The seam of a new block placed over already filled pixels, as a block-sized mask.
struct BlockCut {
  /// width * height bytes, row-major: 1 where the new block's value is kept, 0 where the old value stays.
  std::vector<std::uint8_t> is_new;
  /// Summed error of the pixels on the seam paths (each pixel once).
  double seam_error = 0.0;
};

/// The minimum-error boundary cut of an L-shaped overlap (Efros & Freeman Fig. 2c): the vertical band is columns
/// [0, left_overlap) over all rows, the horizontal band rows [0, top_overlap) over all columns; either may be 0 (no
/// band). With both bands the two paths are joined at the corner: the junction is the pixel of the corner square that
/// minimises (cost of the best vertical path from it down) + (cost of the best horizontal path from it to the right)
/// - its own error; from there one path runs down and one to the right. Pixels right of the vertical path and below
/// the horizontal one (the path pixels included) are new; the corner beyond the junction is old. Without either band
/// the whole block is new. Preconditions: grid covers the block; 0 <= left_overlap <= width, 0 <= top_overlap <=
/// height (asserted). O(width * height).
BlockCut min_error_boundary_cut(ErrorGrid grid, std::int32_t left_overlap, std::int32_t top_overlap);

// --- minimum-error cut on a general graph --------------------------------------------------------------------------

/// An undirected graph of seam candidates: pixels of an overlap, or the vertices of a band of mesh loops.
/// Node n's neighbours are adjacency[adjacency_offsets[n] .. adjacency_offsets[n + 1]); every edge must be listed
/// from both ends (asserted in the cut). node_error[n] is the mismatch between the old and new texture at n, e.g.
/// (h_old - h_new)^2: finite, >= 0. Views only; the caller owns the arrays.
struct SeamGraph {
  std::span<const double> node_error;
  std::span<const std::uint64_t> adjacency_offsets;  ///< node_count + 1 entries, non-decreasing, first 0
  std::span<const std::uint32_t> adjacency;
  std::size_t node_count() const { return node_error.size(); }
};

/// Builds a SeamGraph's adjacency from an undirected edge list (each edge once, either orientation; self-loops and
/// duplicates dropped); neighbours are sorted by index. Use it when the caller has edges rather than CSR arrays.
struct SeamAdjacency {
  std::vector<std::uint64_t> offsets;
  std::vector<std::uint32_t> neighbours;
};
SeamAdjacency make_seam_adjacency(std::size_t node_count,
                                  std::span<const std::pair<std::uint32_t, std::uint32_t>> edges);

/// Which side of a cut a node fell on.
struct GraphCut {
  std::vector<std::uint8_t> is_new;  ///< per node: 1 takes the new texture, 0 keeps the old
  double cut_error = 0.0;            ///< sum over cut edges (a, b) of node_error[a] + node_error[b]
  std::size_t cut_edge_count = 0;
};

/// The minimum s-t cut of Kwatra et al. 2003 on a seam graph: cutting the edge (a, b) costs node_error[a] +
/// node_error[b]; nodes in `old_nodes` (e.g. the band's outer loop, next to the textured set) are forced old, nodes
/// in `new_nodes` (e.g. next to the new region's interior) are forced new, and the cut of least total cost separates
/// them. Handles closed seams (a ring band) and open ones (ending at a mesh border) alike.
/// Exact and deterministic: costs are scaled to integers (relative resolution 2^-50 of the total) and the max flow is
/// Dinic's on them; among equal cuts the one with the smallest old side is returned. Nodes connected to neither set
/// are new. Errors: InvalidArgument when a node is in both sets, an index is out of range, an error is negative or
/// not finite, or the offsets do not describe the adjacency. Memory O(nodes + edges).
Result<GraphCut> minimum_error_cut(const SeamGraph& graph, std::span<const std::uint32_t> old_nodes,
                                   std::span<const std::uint32_t> new_nodes);

/// A seam as a path of nodes.
struct SeamPath {
  std::vector<std::uint32_t> nodes;  ///< from a start node to an end node
  double error = 0.0;                ///< summed node_error of the path's nodes
};

/// The path of least summed node error from any node of `start` to any node of `end` (Dijkstra with node weights;
/// ties by smaller node index, so deterministic): the DP of Efros & Freeman on any graph, and the form of Miura's
/// loop tracing (a seam that follows the band). Errors: InvalidArgument for bad indices or errors (as above);
/// Malformed (message "no path") when no end node can be reached.
Result<SeamPath> minimum_error_path(const SeamGraph& graph, std::span<const std::uint32_t> start,
                                    std::span<const std::uint32_t> end);

// --- blending --------------------------------------------------------------------------------------------------------

/// Signed distance of every node from the seam of a cut, in edges (loops on a band, pixels on a grid): nodes next to a
/// cut edge are at +-0.5, their other neighbours at +-1.5, and so on; positive on the new side. Nodes that no path
/// joins to a seam get +infinity (new) or -infinity (old). Breadth-first, O(nodes + edges).
/// Precondition: is_new.size() == graph.node_count() (asserted).
std::vector<double> seam_distances(const SeamGraph& graph, std::span<const std::uint8_t> is_new);

/// Weight of the new texture at signed distance d from the seam (positive on the new side) for a blend over
/// `blend_width` loops or pixels on either side: smoothstep from 0 at d = -blend_width to 1 at d = +blend_width
/// (0.5 on the seam). blend_width <= 0 is the hard cut: 1 for d > 0, else 0. Result = old + w * (new - old).
double blend_weight(double signed_distance, double blend_width);

}  // namespace grain::quilting
