// UnionFind: disjoint sets over the ids 0..n-1 (4 B per id, path halving), for labelling components, boundary
// loops and merged regions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "grain/core/assert.hpp"
#include "grain/core/status.hpp"

namespace grain {

/// Disjoint sets over the ids 0..size()-1, each id either in a set or (after assign_unset()) in none yet.
///
/// Deterministic: unite() keeps the lower of the two roots as the root, so the same unions in any order give the
/// same roots. merge_into() instead names the root that stays (for callers with their own rule). find() halves
/// paths, which never changes a root. Ids must be below kUnset, the mark of an id in no set.
/// Memory: 4 B per id, allocated once. Not thread-safe (find() writes).
class UnionFind {
 public:
  static constexpr std::uint32_t kUnset = 0xFFFFFFFFu;

  /// `n` ids, each alone in its set. Throws std::bad_alloc as std::vector does.
  explicit UnionFind(std::size_t n = 0);

  /// Makes `n` ids in no set yet (add() and unite() put them in one). Errors: TooLarge when the array cannot be
  /// allocated (then size() is 0).
  [[nodiscard]] Status assign_unset(std::size_t n);
  /// Takes every id out of its set again; size() stays.
  void reset();

  /// Puts `i` in a set of its own unless it is in one.
  void add(std::uint32_t i) {
    if (parent_[i] == kUnset) parent_[i] = i;
  }
  bool is_set(std::uint32_t i) const { return parent_[i] != kUnset; }

  /// The root of i's set (i must be in one).
  std::uint32_t find(std::uint32_t i);
  /// Joins the sets of a and b (adding either if in none); the lower root stays root.
  void unite(std::uint32_t a, std::uint32_t b);
  /// Joins the set of root `from` into that of root `into`, which stays root. Both must be distinct roots.
  void merge_into(std::uint32_t from, std::uint32_t into) {
    GRAIN_ASSERT(from != into && parent_[from] == from && parent_[into] == into);
    parent_[from] = into;
  }

  std::size_t size() const { return parent_.size(); }
  /// The number of sets (roots). O(size()).
  std::uint64_t set_count() const;
  /// The number of ids in no set. O(size()).
  std::uint64_t unset_count() const;

 private:
  std::vector<std::uint32_t> parent_;
};

}  // namespace grain
