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
  /// After the growth, try to dissolve each chart, smallest first, by giving each of its atoms to a touching chart
  /// that still fits: fewer charts and less border at the same bound.
  bool dissolve = true;
};

struct ChartMergeResult {
  std::vector<std::uint32_t> chart_of_atom;  ///< per atom: the lowest atom index of its chart
  std::uint64_t merges = 0;
  std::uint64_t rejected = 0;  ///< merges tried and refused by the cone test
  std::uint64_t dissolved = 0;  ///< charts given away whole to their neighbours after the growth
};

/// Merges atoms into charts by region growing, largest chart first, then dissolves squeezed charts. `area[i]` is
/// atom i's area (fixed point) and `directions[i]` its unit normals (only those that can support its smallest cone are
/// needed: cone_support_candidates()); an atom without directions fits with every chart. Growth: repeatedly the
/// candidate pair of neighbouring charts ranked first (the larger of the two charts' areas, then the larger weighted
/// shared border, smooth length + crease_weight · crease length, then the lower pair of representatives) merges when
/// the smallest cone of the union's directions has a half angle within the bound. A refused pair is never tried
/// again: the cone of a superset is no narrower. Dissolution (options.dissolve): every chart, smallest first, is
/// given away whole when each of its atoms, taken as they come to touch another chart, joins the touching chart it
/// shares the most weighted border with among those that still fit; otherwise it stays as it was. Charts stay
/// connected. A chart is represented by its lowest atom index.
/// Measured against ranking by border length alone (docs/design.md §7, "Charts"): 5-15 % fewer charts; the
/// dissolution removes another 3-16 %.
/// Work: O(E log E) heap and set operations and one cone per tried pair (expected linear in the pair's support
/// directions), most of them decided by two quick tests instead: a union within the bound of one side's axis fits,
/// and one whose sides' smallest cones are too far apart does not.
ChartMergeResult merge_charts(std::span<const std::int64_t> area, std::span<const std::vector<Vec3d>> directions,
                              std::span<const ChartBorder> borders, const ChartMergeOptions& options);

}  // namespace grain
