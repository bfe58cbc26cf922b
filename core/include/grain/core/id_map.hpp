// IdMap: a map from 64-bit ids to 32-bit values in one flat array (open addressing, linear probing), for the hot
// per-element lookups of walks over the mesh, where std::unordered_map spent more time in malloc and pointer
// chasing than in the walk.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "grain/core/assert.hpp"

namespace grain {

/// Ids are any uint64 but kEmpty. The load stays at most 1/2; erasing shifts the following entries back (no
/// tombstones). Not thread-safe.
class IdMap {
 public:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};

  explicit IdMap(std::size_t expected = 16) { rehash(capacity_for(expected)); }

  std::size_t size() const { return size_; }

  /// The value of `id`, inserting `value` when it is absent; the bool says whether it was inserted. The reference
  /// lives until the next insertion or erasure.
  std::pair<std::uint32_t&, bool> try_emplace(std::uint64_t id, std::uint32_t value) {
    GRAIN_ASSERT(id != kEmpty);
    if (2 * (size_ + 1) > slots_.size()) rehash(2 * slots_.size());
    Slot& s = slots_[slot_of(id)];
    if (s.id == id) return {s.value, false};
    s = {id, value};
    ++size_;
    return {s.value, true};
  }

  /// The value of `id`, or nullptr.
  const std::uint32_t* find(std::uint64_t id) const {
    GRAIN_ASSERT(id != kEmpty);
    const Slot& s = slots_[slot_of(id)];
    return s.id == id ? &s.value : nullptr;
  }

  /// Removes `id` if present.
  void erase(std::uint64_t id) {
    GRAIN_ASSERT(id != kEmpty);
    const std::size_t mask = slots_.size() - 1;
    std::size_t hole = slot_of(id);
    if (slots_[hole].id != id) return;
    // Later entries of the probe run move into the hole when their home slot does not lie after it (cyclically).
    for (std::size_t i = (hole + 1) & mask; slots_[i].id != kEmpty; i = (i + 1) & mask) {
      const std::size_t home = home_of(slots_[i].id);
      if (((i - home) & mask) >= ((i - hole) & mask)) {
        slots_[hole] = slots_[i];
        hole = i;
      }
    }
    slots_[hole] = Slot{};
    --size_;
  }

 private:
  struct Slot {
    std::uint64_t id = kEmpty;
    std::uint32_t value = 0;
  };

  static std::size_t capacity_for(std::size_t n) {
    std::size_t c = 16;
    while (c < 2 * n) c *= 2;
    return c;
  }

  // Fibonacci hashing spreads ids that differ in a few low or high bits (tile and local index) over the table.
  std::size_t home_of(std::uint64_t id) const {
    return static_cast<std::size_t>((id * 0x9E3779B97F4A7C15ull) >> shift_) & (slots_.size() - 1);
  }

  // The slot holding id, or the empty slot where it would go.
  std::size_t slot_of(std::uint64_t id) const {
    const std::size_t mask = slots_.size() - 1;
    std::size_t i = home_of(id);
    while (slots_[i].id != id && slots_[i].id != kEmpty) i = (i + 1) & mask;
    return i;
  }

  void rehash(std::size_t capacity) {
    std::vector<Slot> old = std::exchange(slots_, std::vector<Slot>(capacity));
    shift_ = 64;
    for (std::size_t c = capacity; c > 1; c /= 2) --shift_;
    for (const Slot& s : old) {
      if (s.id != kEmpty) slots_[slot_of(s.id)] = s;
    }
  }

  std::vector<Slot> slots_;
  std::size_t size_ = 0;
  int shift_ = 64;
};

}  // namespace grain
