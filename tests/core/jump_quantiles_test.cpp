// jump_quantile_table: exact on a ramp (the jump at distance d is the slope times d times |cos a|), deterministic,
// interpolated between buckets, refusing what cannot give a table.
#include "grain/core/jump_quantiles.hpp"

#include <gtest/gtest.h>

namespace grain {
namespace {

HeightMap ramp(std::int32_t size, float slope_per_px) {
  auto map = HeightMap::create(size, size, 0.1);
  EXPECT_TRUE(map.ok());
  for (std::int32_t y = 0; y < size; ++y) {
    for (std::int32_t x = 0; x < size; ++x) map.value().at(x, y) = slope_per_px * static_cast<float>(x);
  }
  return std::move(map).value();
}

// On t = s·x the jump is s·d·|cos a|; 0.5 % of uniform directions have |cos a| > cos(0.0025π), so the quantile is
// s·d to 3·10⁻⁵ (and float rounding of samples near 64·s).
TEST(JumpQuantileTable, OnARampTheQuantileIsTheSlopeTimesTheDistance) {
  const HeightMap map = ramp(64, 0.01f);
  auto table = jump_quantile_table(map);
  ASSERT_TRUE(table.ok()) << table.error().message;
  const JumpQuantileTable& t = table.value();
  ASSERT_EQ(t.values.size(), 33u);
  EXPECT_EQ(t.values[0], 0.0);
  for (std::size_t i = 1; i < t.values.size(); ++i) {
    const double d = 0.25 * static_cast<double>(i);
    EXPECT_NEAR(t.values[i], 0.01 * d, 2e-4 * d + 1e-6) << "bucket " << i;
  }
  EXPECT_DOUBLE_EQ(t.max_distance_px(), 8.0);
}

// The directional table on the same ramp: along x the jump is the slope times the distance, across it (within the
// 15° bucket around y) at most sin 15° of that; a displacement's sign does not matter.
TEST(JumpQuantileTable, ByDirectionAlongARampItsSlopeAndAcrossItLittle) {
  const HeightMap map = ramp(64, 0.01f);
  auto table = jump_quantile_table(map);
  ASSERT_TRUE(table.ok()) << table.error().message;
  const JumpQuantileTable& t = table.value();
  ASSERT_EQ(t.by_direction.size(), 12u);
  for (const double d : {1.0, 2.5, 6.0}) {
    EXPECT_NEAR(t.at(d, 0.0), 0.01 * d, 2e-4 * d + 1e-6) << d;
    EXPECT_NEAR(t.at(-d, 0.0), t.at(d, 0.0), 0.0) << "the same bucket either way";
    EXPECT_LE(t.at(0.0, d), 0.01 * d * 0.2589 + 1e-6) << d;
    EXPECT_GT(t.at(0.0, d), 0.0);
    EXPECT_LT(t.at(0.0, d), t.at(d, 0.0));
  }
}

TEST(JumpQuantileTable, IsTheSameTwiceAndInterpolatesBetweenBucketsAndClampsBeyond) {
  auto map = HeightMap::create(48, 40, 0.1);
  ASSERT_TRUE(map.ok());
  for (std::int32_t y = 0; y < 40; ++y) {
    for (std::int32_t x = 0; x < 48; ++x) map.value().at(x, y) = static_cast<float>((x * 7 + y * 13) % 11) / 10.0f;
  }
  auto a = jump_quantile_table(map.value());
  auto b = jump_quantile_table(map.value());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.value().values, b.value().values);
  const JumpQuantileTable& t = a.value();
  EXPECT_DOUBLE_EQ(t.at(0.25), t.values[1]);
  EXPECT_DOUBLE_EQ(t.at(0.375), 0.5 * (t.values[1] + t.values[2]));
  EXPECT_DOUBLE_EQ(t.at(100.0), t.values.back());
  EXPECT_DOUBLE_EQ(t.at(-1.0), 0.0);
  JumpQuantileOptions other;
  other.seed = 2;
  auto c = jump_quantile_table(map.value(), other);
  ASSERT_TRUE(c.ok());
  EXPECT_NE(c.value().values, t.values);
}

TEST(JumpQuantileTable, RefusesATooSmallTextureAndBadOptions) {
  EXPECT_FALSE(jump_quantile_table(ramp(17, 0.1f)).ok());
  EXPECT_FALSE(jump_quantile_table(HeightMap{}).ok());
  const HeightMap map = ramp(64, 0.1f);
  for (const JumpQuantileOptions& o :
       {JumpQuantileOptions{.quantile = 1.0}, JumpQuantileOptions{.step_px = 0.0},
        JumpQuantileOptions{.max_distance_px = 0.1}, JumpQuantileOptions{.samples_per_bucket = 10}}) {
    EXPECT_FALSE(jump_quantile_table(map, o).ok());
  }
  HeightMap bad = ramp(64, 0.1f);
  bad.at(3, 3) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(jump_quantile_table(bad).ok());
}

}  // namespace
}  // namespace grain
