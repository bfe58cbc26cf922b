// Growing charts from small atoms (regions whose normals already fit a narrow cone): neighbouring charts merge,
// longest smooth shared border first, as long as the union's normals still fit in a cone of the given half angle.
// The charts' borders then run along creases where there are any and stay short elsewhere (docs/design.md §7,
// "Charts"). Pure graph code: the result depends on the atoms' order and measures, never on summation order.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "grain/core/direction_cone.hpp"
#include "grain/core/geometry.hpp"

namespace grain {

/// A border shared by atoms a != b: its length and the part of it that runs along creases, in the caller's
/// fixed-point unit. Several entries for the same pair add up.
struct ChartBorder {
  std::uint32_t a = 0;
  std::uint32_t b = 0;
  std::int64_t length = 0;
  std::int64_t crease_length = 0;  ///< <= length
};

struct ChartMergeOptions {
  double max_half_angle_rad = 0;  ///< the cone every chart's normals must fit in, in (0, 90°)
  /// Weight of crease length against smooth length when ranking merges: a border along a crease hides its seam,
  /// so it is the last to be merged away.
  double crease_weight = 0.1;
};

struct ChartMergeResult {
  std::vector<std::uint32_t> chart_of_atom;  ///< per atom: the lowest atom index of its chart
  std::uint64_t merges = 0;
  std::uint64_t rejected = 0;  ///< merges tried and refused by the cone test
};

/// Merges atoms into charts by region growing, largest chart first. `area[i]` is atom i's area (fixed point) and
/// `directions[i]` its unit normals (only those that can support its smallest cone are needed:
/// cone_support_candidates()); an atom without directions fits with every chart. Repeatedly the candidate pair of
/// neighbouring charts ranked first (the larger of the two charts' areas, then the larger weighted shared border,
/// smooth length + crease_weight · crease length, then the lower pair of representatives) merges when the smallest
/// cone of the union's directions has a half angle within the bound. A refused pair is never tried again: the cone of
/// a superset is no narrower. A chart is represented by its lowest atom index.
/// Measured against ranking by border length alone (docs/design.md §7, "Charts"): 5-15 % fewer charts.
/// Work: O(E log E) heap operations and one cone per tried pair (expected linear in the pair's support directions).
ChartMergeResult merge_charts(std::span<const std::int64_t> area, std::span<const std::vector<Vec3d>> directions,
                              std::span<const ChartBorder> borders, const ChartMergeOptions& options);

}  // namespace grain
