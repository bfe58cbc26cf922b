// Sorting the edge lists of mesh graphs: pairs of node ids, each node with a handful of pairs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace grain {

using NodePair = std::pair<std::uint32_t, std::uint32_t>;

/// Sorts `pairs` lexicographically, as std::sort would, in O(pairs + node_count): a counting sort by the first
/// node (every first < node_count), then an insertion sort of each node's few seconds. For graphs whose nodes have
/// bounded degree (mesh edges); a node with many pairs costs the square of their count.
void sort_node_pairs(std::vector<NodePair>& pairs, std::size_t node_count);

/// sort_node_pairs, then every repeated pair removed.
void sort_unique_node_pairs(std::vector<NodePair>& pairs, std::size_t node_count);

}  // namespace grain
