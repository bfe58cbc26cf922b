#include "grain/core/pair_sort.hpp"

#include <algorithm>
#include <functional>

namespace grain {

void sort_node_pairs(std::vector<NodePair>& pairs, std::size_t node_count) {
  const NodeGroups<std::uint32_t> seconds = group_by_node<std::uint32_t>(
      node_count,
      [&pairs](auto&& emit) {
        for (const NodePair& p : pairs) emit(p.first, p.second);
      },
      std::less<>());
  for (std::size_t v = 0; v < node_count; ++v) {
    for (std::size_t k = seconds.begin[v]; k < seconds.begin[v + 1]; ++k) {
      pairs[k] = {static_cast<std::uint32_t>(v), seconds.items[k]};
    }
  }
}

void sort_unique_node_pairs(std::vector<NodePair>& pairs, std::size_t node_count) {
  sort_node_pairs(pairs, node_count);
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
}

}  // namespace grain
