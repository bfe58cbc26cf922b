// UnionFind: the lower root stays root whatever the order of unions, unset ids join no set until added, merge_into
// keeps the named root, long chains keep their root under path halving, and the counts follow.
#include "grain/core/union_find.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

namespace grain {
namespace {

std::vector<std::uint32_t> roots(UnionFind& uf) {
  std::vector<std::uint32_t> out(uf.size());
  for (std::uint32_t i = 0; i < out.size(); ++i) out[i] = uf.find(i);
  return out;
}

TEST(UnionFind, StartsWithEveryIdAloneInItsSet) {
  UnionFind uf(4);
  EXPECT_EQ(roots(uf), (std::vector<std::uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(uf.set_count(), 4u);
  EXPECT_EQ(uf.unset_count(), 0u);
}

TEST(UnionFind, TheLowestIdOfASetIsItsRoot) {
  UnionFind uf(6);
  uf.unite(5, 3);
  uf.unite(3, 4);
  uf.unite(4, 1);
  EXPECT_EQ(roots(uf), (std::vector<std::uint32_t>{0, 1, 2, 1, 1, 1}));
  EXPECT_EQ(uf.set_count(), 3u);
}

TEST(UnionFind, AnyOrderOfTheSameUnionsGivesTheSameRoots) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> unions;
  std::mt19937 rng(7);
  for (int k = 0; k < 300; ++k) unions.emplace_back(rng() % 200, rng() % 200);
  UnionFind first(200);
  for (const auto& [a, b] : unions) first.unite(a, b);
  const std::vector<std::uint32_t> expected = roots(first);
  for (int trial = 0; trial < 10; ++trial) {
    std::shuffle(unions.begin(), unions.end(), rng);
    UnionFind uf(200);
    for (const auto& [a, b] : unions) uf.unite(b, a);
    EXPECT_EQ(roots(uf), expected);
  }
  for (std::uint32_t i = 0; i < expected.size(); ++i) EXPECT_LE(expected[i], i);
}

TEST(UnionFind, UnsetIdsJoinNoSetUntilAddedOrUnited) {
  UnionFind uf;
  ASSERT_TRUE(uf.assign_unset(6).ok());
  EXPECT_EQ(uf.size(), 6u);
  EXPECT_EQ(uf.unset_count(), 6u);
  EXPECT_EQ(uf.set_count(), 0u);
  uf.unite(4, 2);
  uf.add(5);
  uf.add(5);
  EXPECT_FALSE(uf.is_set(0));
  EXPECT_TRUE(uf.is_set(4));
  EXPECT_EQ(uf.find(4), 2u);
  EXPECT_EQ(uf.find(5), 5u);
  EXPECT_EQ(uf.unset_count(), 3u);
  EXPECT_EQ(uf.set_count(), 2u);
}

TEST(UnionFind, ResetTakesEveryIdOutOfItsSetAndKeepsTheSize) {
  UnionFind uf(5);
  uf.unite(0, 4);
  uf.reset();
  EXPECT_EQ(uf.size(), 5u);
  EXPECT_EQ(uf.unset_count(), 5u);
  EXPECT_EQ(uf.set_count(), 0u);
  uf.unite(3, 1);
  EXPECT_EQ(uf.find(3), 1u);
  EXPECT_EQ(uf.set_count(), 1u);
}

TEST(UnionFind, MergeIntoKeepsTheNamedRootEvenWhenItIsHigher) {
  UnionFind uf(4);
  uf.merge_into(0, 3);
  uf.merge_into(1, 3);
  uf.unite(1, 2);  // 3 and 2: the lower root wins
  EXPECT_EQ(roots(uf), (std::vector<std::uint32_t>{2, 2, 2, 2}));
}

TEST(UnionFind, ALongChainKeepsItsRootAsPathsAreHalved) {
  constexpr std::uint32_t kLength = 1000;
  UnionFind uf(kLength);
  for (std::uint32_t i = 0; i + 1 < kLength; ++i) uf.merge_into(i, i + 1);
  for (int pass = 0; pass < 3; ++pass) {
    for (std::uint32_t i = 0; i < kLength; ++i) ASSERT_EQ(uf.find(i), kLength - 1);
  }
  EXPECT_EQ(uf.set_count(), 1u);
}

}  // namespace
}  // namespace grain
