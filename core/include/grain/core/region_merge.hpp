// Merging small regions into the neighbour they share the longest boundary with (Miura 2011 §4.1 leaves tiny bins'
// components to the planner; DESIGN.md §2.3 merges them first). Pure graph code on integer measures.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace grain {

/// A boundary shared by two regions a != b, its length in the caller's fixed-point unit. Several edges between the
/// same pair add up.
struct RegionBoundary {
  std::uint32_t a = 0;
  std::uint32_t b = 0;
  std::int64_t length = 0;
};

/// Optional constraints and notifications of merge_small_regions().
struct MergeHooks {
  /// May region `small` (under the threshold) merge into `host`? Both are current representatives. Absent: always.
  std::function<bool(std::uint32_t small, std::uint32_t host)> can_merge;
  /// Called after `small` merged into `host` (host stays the representative).
  std::function<void(std::uint32_t small, std::uint32_t host)> merged;
};

/// Merges regions until none is left under the threshold: repeatedly the smallest region (by area, ties: lower
/// index) whose area is below `min_area`, or that `must_merge` flags (whatever its area), merges into the
/// neighbour with the longest shared boundary (ties: the larger area, then the lower index) that hooks.can_merge
/// allows; the host keeps its index as representative and gains the area and the boundaries. A region with no
/// allowed neighbour stays as it is. Areas and lengths are integers (fixed point), so the result does not depend
/// on the order in which the caller summed them, and indices are the caller's canonical order.
/// Inputs: area.size() regions; must_merge (non-zero: must merge) empty or of the same size; boundaries with a, b < area.size(), a != b.
/// Returns, for every region, the representative it ended in (itself when it stayed). Work O((R + E) log R).
std::vector<std::uint32_t> merge_small_regions(std::span<const std::int64_t> area,
                                               std::span<const RegionBoundary> boundaries, std::int64_t min_area,
                                               std::span<const std::uint8_t> must_merge = {}, const MergeHooks& hooks = {});

}  // namespace grain
