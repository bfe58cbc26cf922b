// IdMap: the first value given for an id stays, later ones only report it; ids that collide in the table (the same
// low or high bits) stay apart through growth; absent ids are not found.
#include "grain/core/id_map.hpp"

#include <gtest/gtest.h>

#include <map>
#include <random>

namespace grain {
namespace {

TEST(IdMap, KeepsTheFirstValueOfAnId) {
  IdMap map;
  EXPECT_EQ(map.try_emplace(7, 1), (std::pair<std::uint32_t, bool>{1, true}));
  EXPECT_EQ(map.try_emplace(7, 2), (std::pair<std::uint32_t, bool>{1, false}));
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
}

}  // namespace
}  // namespace grain
