#include "grain/core/pair_sort.hpp"

#include <algorithm>

#include "grain/core/assert.hpp"

namespace grain {

void sort_node_pairs(std::vector<NodePair>& pairs, std::size_t node_count) {
  std::vector<std::size_t> begin(node_count + 1, 0);
  for (const NodePair& p : pairs) {
    GRAIN_ASSERT(p.first < node_count);
    ++begin[std::size_t{p.first} + 1];
  }
  for (std::size_t v = 0; v < node_count; ++v) begin[v + 1] += begin[v];
  std::vector<std::uint32_t> second(pairs.size());
  {
    std::vector<std::size_t> cursor(begin.begin(), begin.end() - 1);
    for (const NodePair& p : pairs) second[cursor[p.first]++] = p.second;
  }
  for (std::size_t v = 0; v < node_count; ++v) {  // indices, not pointers: an empty list has no data() to offset
    for (std::size_t i = begin[v] + 1; i < begin[v + 1]; ++i) {
      const std::uint32_t x = second[i];
      std::size_t j = i;
      for (; j > begin[v] && second[j - 1] > x; --j) second[j] = second[j - 1];
      second[j] = x;
    }
    for (std::size_t k = begin[v]; k < begin[v + 1]; ++k) pairs[k] = {static_cast<std::uint32_t>(v), second[k]};
  }
}

void sort_unique_node_pairs(std::vector<NodePair>& pairs, std::size_t node_count) {
  sort_node_pairs(pairs, node_count);
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
}

}  // namespace grain
