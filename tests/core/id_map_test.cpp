// IdMap: the first value given for an id stays, later ones only report it; ids that collide in the table (the same
// low or high bits) stay apart through growth and erasure; absent and erased ids are not found.
#include "grain/core/id_map.hpp"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <vector>

namespace grain {
namespace {

TEST(IdMap, KeepsTheFirstValueOfAnId) {
  IdMap map;
  const auto [first, added] = map.try_emplace(7, 1);
  EXPECT_EQ(first, 1u);
  EXPECT_TRUE(added);
  const auto [again, added_again] = map.try_emplace(7, 2);
  EXPECT_EQ(again, 1u);
  EXPECT_FALSE(added_again);
  ASSERT_NE(map.find(7), nullptr);
  EXPECT_EQ(*map.find(7), 1u);
  EXPECT_EQ(map.find(8), nullptr);
  EXPECT_EQ(map.size(), 1u);
}

TEST(IdMap, AgreesWithAStdMapThroughGrowth) {
  IdMap map(1);
  std::map<std::uint64_t, std::uint32_t> reference;
  std::mt19937_64 rng(5);
  for (std::uint32_t i = 0; i < 20000; ++i) {
    // Tile-and-index ids like the walks use, and ids that differ only in their high or low bits.
    const std::uint64_t id = i % 3 == 0 ? (std::uint64_t{i % 7} << 32) | (rng() % 5000)
                             : i % 3 == 1 ? std::uint64_t{i} << 40
                                          : rng() % (IdMap::kEmpty - 1);
    const auto [value, added] = map.try_emplace(id, i);
    const auto [it, ref_added] = reference.try_emplace(id, i);
    EXPECT_EQ(added, ref_added);
    EXPECT_EQ(value, it->second);
  }
  EXPECT_EQ(map.size(), reference.size());
  for (const auto& [id, value] : reference) {
    ASSERT_NE(map.find(id), nullptr);
    EXPECT_EQ(*map.find(id), value);
  }
  // Erase every other id, and some that are absent; the rest stay found, with their values.
  std::size_t k = 0;
  std::vector<std::uint64_t> erased;
  for (auto it = reference.begin(); it != reference.end(); ++k) {
    if (k % 2 == 0) {
      erased.push_back(it->first);
      map.erase(it->first);
      map.erase(it->first ^ 0x5555);  // most likely absent; erased from both when present
      reference.erase(it->first ^ 0x5555);
      it = reference.erase(it);
    } else {
      ++it;
    }
  }
  EXPECT_EQ(map.size(), reference.size());
  for (const auto& [id, value] : reference) {
    ASSERT_NE(map.find(id), nullptr) << id;
    EXPECT_EQ(*map.find(id), value);
  }
  for (const std::uint64_t id : erased) EXPECT_EQ(map.find(id), nullptr) << id;
  map.try_emplace(3, 9).first = 11;  // the value is the caller's to change
  EXPECT_EQ(*map.find(3), 11u);
}

}  // namespace
}  // namespace grain
