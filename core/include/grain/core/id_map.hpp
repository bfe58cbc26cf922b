// IdMap: a map from 64-bit ids to 32-bit values in one flat array (open addressing, linear probing), for the hot
// per-element lookups of walks over the mesh, where std::unordered_map spent more time in malloc and pointer
// chasing than in the walk.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "grain/core/assert.hpp"

namespace grain {

/// Ids are any uint64 but kEmpty. The load stays at most 3/4 (12 B a slot: 16 to 32 B an entry, less than a node of
/// std::unordered_map takes, which matters on bands of millions of vertices); erasing shifts the following entries
/// back (no tombstones). Not thread-safe.
class IdMap {
 public:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};

  explicit IdMap(std::size_t expected = 16) { rehash(capacity_for(expected)); }

  std::size_t size() const { return size_; }

  /// The value of `id`, inserting `value` when it is absent; the bool says whether it was inserted. The reference
  /// lives until the next insertion or erasure.
  std::pair<std::uint32_t&, bool> try_emplace(std::uint64_t id, std::uint32_t value) {
    GRAIN_ASSERT(id != kEmpty);
    if (4 * (size_ + 1) > 3 * ids_.size()) rehash(2 * ids_.size());
    const std::size_t i = slot_of(id);
    if (ids_[i] == id) return {values_[i], false};
    ids_[i] = id;
    values_[i] = value;
    ++size_;
    return {values_[i], true};
  }

  /// The value of `id`, or nullptr.
  const std::uint32_t* find(std::uint64_t id) const {
    GRAIN_ASSERT(id != kEmpty);
    const std::size_t i = slot_of(id);
    return ids_[i] == id ? &values_[i] : nullptr;
  }

  /// Removes `id` if present.
  void erase(std::uint64_t id) {
    GRAIN_ASSERT(id != kEmpty);
    const std::size_t mask = ids_.size() - 1;
    std::size_t hole = slot_of(id);
    if (ids_[hole] != id) return;
    // Later entries of the probe run move into the hole when their home slot does not lie after it (cyclically).
    for (std::size_t i = (hole + 1) & mask; ids_[i] != kEmpty; i = (i + 1) & mask) {
      const std::size_t home = home_of(ids_[i]);
      if (((i - home) & mask) >= ((i - hole) & mask)) {
        ids_[hole] = ids_[i];
        values_[hole] = values_[i];
        hole = i;
      }
    }
    ids_[hole] = kEmpty;
    --size_;
  }

 private:
  static std::size_t capacity_for(std::size_t n) {
    std::size_t c = 16;
    while (3 * c < 4 * n) c *= 2;
    return c;
  }

  // Fibonacci hashing spreads ids that differ in a few low or high bits (tile and local index) over the table.
  std::size_t home_of(std::uint64_t id) const {
    return static_cast<std::size_t>((id * 0x9E3779B97F4A7C15ull) >> shift_) & (ids_.size() - 1);
  }

  // The slot holding id, or the empty slot where it would go.
  std::size_t slot_of(std::uint64_t id) const {
    const std::size_t mask = ids_.size() - 1;
    std::size_t i = home_of(id);
    while (ids_[i] != id && ids_[i] != kEmpty) i = (i + 1) & mask;
    return i;
  }

  void rehash(std::size_t capacity) {
    std::vector<std::uint64_t> old_ids = std::exchange(ids_, std::vector<std::uint64_t>(capacity, kEmpty));
    std::vector<std::uint32_t> old_values = std::exchange(values_, std::vector<std::uint32_t>(capacity, 0));
    shift_ = 64;
    for (std::size_t c = capacity; c > 1; c /= 2) --shift_;
    for (std::size_t k = 0; k < old_ids.size(); ++k) {
      if (old_ids[k] == kEmpty) continue;
      const std::size_t i = slot_of(old_ids[k]);
      ids_[i] = old_ids[k];
      values_[i] = old_values[k];
    }
  }

  std::vector<std::uint64_t> ids_;
  std::vector<std::uint32_t> values_;
  std::size_t size_ = 0;
  int shift_ = 64;
};

}  // namespace grain
