// merge_small_regions: the longest shared boundary wins, ties go by area then index, merging repeats until nothing
// is under the threshold, isolated small regions stay, forced merges happen at any threshold, hooks constrain.
#include "grain/core/region_merge.hpp"

#include <gtest/gtest.h>

namespace grain {
namespace {

TEST(RegionMerge, SmallRegionJoinsTheNeighbourWithTheLongestSharedBoundary) {
  // 0 (small) touches 1 over 5 and 2 over 7 (two boundaries of 3 and 4 that add up).
  const std::vector<std::int64_t> area{10, 100, 50};
  const std::vector<RegionBoundary> edges{{0, 1, 5}, {0, 2, 3}, {2, 0, 4}, {1, 2, 1}};
  const auto rep = merge_small_regions(area, edges, 20);
  EXPECT_EQ(rep, (std::vector<std::uint32_t>{2, 1, 2}));
}

TEST(RegionMerge, TiesGoToTheLargerAreaThenTheLowerIndex) {
  const std::vector<std::int64_t> area{10, 100, 200, 200};
  const std::vector<RegionBoundary> by_area{{0, 1, 5}, {0, 2, 5}};
  EXPECT_EQ(merge_small_regions(area, by_area, 20)[0], 2u);
  const std::vector<RegionBoundary> by_index{{0, 3, 5}, {0, 2, 5}};
  EXPECT_EQ(merge_small_regions(area, by_index, 20)[0], 2u);
}

TEST(RegionMerge, RepeatsUntilNoneIsUnderTheThresholdAndIsolatedRegionsStay) {
  // A chain 0-1-2-3 of small regions and a big one 4 next to 3; 5 is small and alone.
  const std::vector<std::int64_t> area{5, 6, 7, 8, 1000, 3};
  const std::vector<RegionBoundary> edges{{0, 1, 2}, {1, 2, 2}, {2, 3, 2}, {3, 4, 1}};
  const auto rep = merge_small_regions(area, edges, 30);
  // 0 (5) -> 1 (11); 2 (7) -> 1 or 3: boundaries 2 and 2, larger area 1 (11) -> 1 (18); 3 (8) -> 1 (26) over 2
  // (boundary 2 vs 4's 1); 1 (26) is still under 30 -> 4. 5 stays.
  EXPECT_EQ(rep, (std::vector<std::uint32_t>{4, 4, 4, 4, 4, 5}));
  // Threshold 0: nothing merges.
  const auto none = merge_small_regions(area, edges, 0);
  for (std::uint32_t i = 0; i < none.size(); ++i) EXPECT_EQ(none[i], i);
}

TEST(RegionMerge, FlaggedRegionsMergeAtAnyThreshold) {
  const std::vector<std::int64_t> area{0, 100, 100};
  const std::vector<RegionBoundary> edges{{0, 1, 1}, {0, 2, 2}};
  const std::vector<std::uint8_t> must{1, 0, 0};
  EXPECT_EQ(merge_small_regions(area, edges, 0, must), (std::vector<std::uint32_t>{2, 1, 2}));
}

TEST(RegionMerge, HooksCanRefuseAHostAndSeeEveryMerge) {
  const std::vector<std::int64_t> area{10, 100, 100};
  const std::vector<RegionBoundary> edges{{0, 1, 9}, {0, 2, 2}};
  std::vector<std::pair<std::uint32_t, std::uint32_t>> seen;
  MergeHooks hooks;
  hooks.can_merge = [](std::uint32_t, std::uint32_t host) { return host != 1; };
  hooks.merged = [&](std::uint32_t small, std::uint32_t host) { seen.emplace_back(small, host); };
  EXPECT_EQ(merge_small_regions(area, edges, 20, {}, hooks), (std::vector<std::uint32_t>{2, 1, 2}));
  EXPECT_EQ(seen, (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{0, 2}}));
  hooks.can_merge = [](std::uint32_t, std::uint32_t) { return false; };
  EXPECT_EQ(merge_small_regions(area, edges, 20, {}, hooks), (std::vector<std::uint32_t>{0, 1, 2}));
}

}  // namespace
}  // namespace grain
