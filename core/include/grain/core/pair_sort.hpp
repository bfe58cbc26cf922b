// Sorting the edge lists of mesh graphs: items keyed by a node id, each node with a handful of them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "grain/core/assert.hpp"

namespace grain {

/// Items grouped by node: node v's are items[begin[v]] .. items[begin[v + 1] - 1].
template <class Item>
struct NodeGroups {
  std::vector<std::size_t> begin;  ///< node count + 1
  std::vector<Item> items;
};

/// Groups the items that `each` emits by their node (a counting sort), then orders each node's items by `less` (an
/// insertion sort, stable: equal items stay in the order they were emitted). `each(emit)` calls emit(node, item)
/// with node < node_count for every item; it is called twice and must emit the same items in the same order both
/// times. O(items + node_count) where nodes have a few items each (mesh vertices and their edges); a node with k
/// items costs k². Memory: the items and 8 B a node.
template <class Item, class Each, class Less>
NodeGroups<Item> group_by_node(std::size_t node_count, Each&& each, Less&& less) {
  NodeGroups<Item> g;
  g.begin.assign(node_count + 1, 0);
  each([&g, node_count](std::size_t node, const Item&) {
    GRAIN_ASSERT(node < node_count);
    ++g.begin[node + 1];
  });
  for (std::size_t v = 0; v < node_count; ++v) g.begin[v + 1] += g.begin[v];
  g.items.resize(g.begin.back());
  {
    std::vector<std::size_t> cursor(g.begin.begin(), g.begin.end() - 1);
    each([&g, &cursor](std::size_t node, const Item& item) { g.items[cursor[node]++] = item; });
  }
  for (std::size_t v = 0; v < node_count; ++v) {  // indices, not pointers: an empty list has no data() to offset
    for (std::size_t i = g.begin[v] + 1; i < g.begin[v + 1]; ++i) {
      const Item x = g.items[i];
      std::size_t j = i;
      for (; j > g.begin[v] && less(x, g.items[j - 1]); --j) g.items[j] = g.items[j - 1];
      g.items[j] = x;
    }
  }
  return g;
}

using NodePair = std::pair<std::uint32_t, std::uint32_t>;

/// Sorts `pairs` lexicographically, as std::sort would, with group_by_node() (every first < node_count).
void sort_node_pairs(std::vector<NodePair>& pairs, std::size_t node_count);

/// sort_node_pairs, then every repeated pair removed.
void sort_unique_node_pairs(std::vector<NodePair>& pairs, std::size_t node_count);

}  // namespace grain
