// UnionFind: the forest of parent ids, halved on every find.
#include "grain/core/union_find.hpp"

#include <algorithm>
#include <new>
#include <string>

namespace grain {

UnionFind::UnionFind(std::size_t n) : parent_(n) {
  GRAIN_ASSERT(n <= kUnset);
  for (std::size_t i = 0; i < n; ++i) parent_[i] = static_cast<std::uint32_t>(i);
}

Status UnionFind::assign_unset(std::size_t n) {
  GRAIN_ASSERT(n <= std::size_t{kUnset} + 1);
  try {
    parent_.assign(n, kUnset);
  } catch (const std::bad_alloc&) {
    parent_ = {};
    return Error{ErrorCode::TooLarge, "cannot allocate the union-find array for " + std::to_string(n) + " ids"};
  }
  return {};
}

void UnionFind::reset() { std::fill(parent_.begin(), parent_.end(), kUnset); }

std::uint32_t UnionFind::find(std::uint32_t i) {
  GRAIN_ASSERT(is_set(i));
  while (parent_[i] != i) {
    parent_[i] = parent_[parent_[i]];
    i = parent_[i];
  }
  return i;
}

void UnionFind::unite(std::uint32_t a, std::uint32_t b) {
  add(a);
  add(b);
  const std::uint32_t ra = find(a), rb = find(b);
  if (ra < rb) {
    parent_[rb] = ra;
  } else if (rb < ra) {
    parent_[ra] = rb;
  }
}

std::uint64_t UnionFind::set_count() const {
  std::uint64_t roots = 0;
  for (std::size_t i = 0; i < parent_.size(); ++i) roots += parent_[i] == i ? 1 : 0;
  return roots;
}

std::uint64_t UnionFind::unset_count() const {
  return static_cast<std::uint64_t>(std::count(parent_.begin(), parent_.end(), kUnset));
}

}  // namespace grain
