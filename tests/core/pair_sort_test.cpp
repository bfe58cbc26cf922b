#include "grain/core/pair_sort.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace grain {
namespace {

std::vector<NodePair> random_pairs(std::size_t count, std::uint32_t nodes, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::uint32_t> node(0, nodes - 1);
  std::vector<NodePair> pairs(count);
  for (NodePair& p : pairs) p = {node(rng), node(rng)};
  return pairs;
}

TEST(PairSort, OrdersLikeStdSortWithRepeatsKept) {
  for (const std::uint32_t nodes : {1U, 7U, 1000U}) {
    std::vector<NodePair> pairs = random_pairs(5000, nodes, nodes);
    std::vector<NodePair> expected = pairs;
    std::sort(expected.begin(), expected.end());
    sort_node_pairs(pairs, nodes);
    EXPECT_EQ(pairs, expected) << nodes << " nodes";
  }
}

TEST(PairSort, UniqueDropsEveryRepeat) {
  std::vector<NodePair> pairs = {{3, 1}, {0, 2}, {3, 1}, {0, 2}, {0, 1}, {5, 0}, {3, 1}};
  sort_unique_node_pairs(pairs, 6);
  EXPECT_EQ(pairs, (std::vector<NodePair>{{0, 1}, {0, 2}, {3, 1}, {5, 0}}));
}

TEST(PairSort, EmptyAndNodesWithoutPairs) {
  std::vector<NodePair> pairs;
  sort_unique_node_pairs(pairs, 10);
  EXPECT_TRUE(pairs.empty());
  pairs = {{9, 9}, {9, 0}};
  sort_node_pairs(pairs, 10);
  EXPECT_EQ(pairs, (std::vector<NodePair>{{9, 0}, {9, 9}}));
}

}  // namespace
}  // namespace grain
