// Tests of grain::HeightMap: construction limits, value range, bilinear and bicubic sampling, normalisation.
#include "grain/core/height_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>

namespace grain {
namespace {

// A w x h map whose sample (x, y) is f(x, y).
template <class F>
HeightMap make_map(std::int32_t w, std::int32_t h, double pitch, F f) {
  Result<HeightMap> created = HeightMap::create(w, h, pitch);
  EXPECT_TRUE(created.ok());
  HeightMap map = std::move(created).value();
  for (std::int32_t y = 0; y < h; ++y) {
    for (std::int32_t x = 0; x < w; ++x) map.at(x, y) = f(x, y);
  }
  return map;
}

TEST(HeightMap, DefaultIsEmpty) {
  const HeightMap map;
  EXPECT_TRUE(map.is_empty());
  EXPECT_EQ(map.width(), 0);
  EXPECT_EQ(map.pixel_count(), 0u);
  EXPECT_EQ(map.min(), 0.0f);
  EXPECT_EQ(map.max(), 0.0f);
  EXPECT_EQ(map.mean(), 0.0);
}

TEST(HeightMap, CreateFillsAndStoresRowMajor) {
  Result<HeightMap> created = HeightMap::create(3, 2, 0.05, 7.0f);
  ASSERT_TRUE(created.ok());
  HeightMap map = std::move(created).value();
  EXPECT_EQ(map.width(), 3);
  EXPECT_EQ(map.height(), 2);
  EXPECT_EQ(map.pixel_count(), 6u);
  EXPECT_DOUBLE_EQ(map.pixel_pitch_mm(), 0.05);
  for (float s : map.samples()) EXPECT_EQ(s, 7.0f);
  map.at(2, 1) = 1.0f;
  EXPECT_EQ(map.samples()[5], 1.0f);
  EXPECT_EQ(map.row(1)[2], 1.0f);
  EXPECT_EQ(map.row(1).size(), 3u);
}

TEST(HeightMap, RejectsNonPositiveSize) {
  EXPECT_EQ(HeightMap::create(0, 5, 1.0).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(HeightMap::create(5, -1, 1.0).error().code, ErrorCode::InvalidArgument);
}

TEST(HeightMap, RejectsBadPitch) {
  EXPECT_EQ(HeightMap::create(2, 2, -0.1).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(HeightMap::create(2, 2, std::numeric_limits<double>::quiet_NaN()).error().code,
            ErrorCode::InvalidArgument);
  EXPECT_TRUE(HeightMap::create(2, 2, 0.0).ok());  // 0 = unknown
}

TEST(HeightMap, RejectsSizeThatCannotBeAllocated) {
  // 2^31-1 squared floats is about 16 EiB: refused without crashing.
  const Result<HeightMap> huge = HeightMap::create(std::numeric_limits<std::int32_t>::max(),
                                                   std::numeric_limits<std::int32_t>::max(), 1.0);
  ASSERT_FALSE(huge.ok());
  EXPECT_EQ(huge.error().code, ErrorCode::TooLarge);
}

TEST(HeightMap, RangeAndMean) {
  const HeightMap map = make_map(4, 3, 1.0, [](int x, int y) { return static_cast<float>(x + 10 * y) - 5.0f; });
  EXPECT_EQ(map.min(), -5.0f);
  EXPECT_EQ(map.max(), 18.0f);
  // Mean of x over 0..3 is 1.5, of 10y over 0..2 is 10.
  EXPECT_DOUBLE_EQ(map.mean(), 1.5 + 10.0 - 5.0);
}

TEST(HeightMap, RangeIgnoresNaN) {
  HeightMap map = make_map(3, 1, 1.0, [](int x, int) { return static_cast<float>(x); });
  map.at(0, 0) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(map.min(), 1.0f);
  EXPECT_EQ(map.max(), 2.0f);
}

TEST(HeightMap, BilinearIsExactAtPixelCentres) {
  const HeightMap map = make_map(5, 4, 0.1, [](int x, int y) { return std::sin(0.7f * static_cast<float>(x)) + 3.0f * std::cos(1.3f * static_cast<float>(y)); });
  for (Wrap wrap : {Wrap::Clamp, Wrap::Repeat}) {
    for (int y = 0; y < 4; ++y) {
      for (int x = 0; x < 5; ++x) {
        EXPECT_EQ(map.sample_bilinear_px(x + 0.5, y + 0.5, wrap), map.at(x, y));
        EXPECT_EQ(map.sample_bicubic_px(x + 0.5, y + 0.5, wrap), map.at(x, y));
        EXPECT_NEAR(map.sample_bilinear_mm((x + 0.5) * 0.1, (y + 0.5) * 0.1, wrap), map.at(x, y), 1e-5f);
      }
    }
  }
}

TEST(HeightMap, BilinearInterpolatesMidpoints) {
  const HeightMap map = make_map(2, 2, 1.0, [](int x, int y) { return static_cast<float>(x + 2 * y); });
  // Values 0 1 / 2 3; between the four centres lies their average.
  EXPECT_FLOAT_EQ(map.sample_bilinear_px(1.0, 1.0, Wrap::Clamp), 1.5f);
  EXPECT_FLOAT_EQ(map.sample_bilinear_px(1.0, 0.5, Wrap::Clamp), 0.5f);
  EXPECT_FLOAT_EQ(map.sample_bilinear_px(0.5, 1.0, Wrap::Clamp), 1.0f);
  EXPECT_FLOAT_EQ(map.sample_bilinear_px(0.75, 0.5, Wrap::Clamp), 0.25f);
}

TEST(HeightMap, ClampHoldsBorderValues) {
  const HeightMap map = make_map(3, 1, 1.0, [](int x, int) { return static_cast<float>(x * x); });  // 0 1 4
  EXPECT_EQ(map.sample_bilinear_px(0.0, 0.5, Wrap::Clamp), 0.0f);
  EXPECT_EQ(map.sample_bilinear_px(-100.0, 0.5, Wrap::Clamp), 0.0f);
  EXPECT_EQ(map.sample_bilinear_px(3.0, 0.5, Wrap::Clamp), 4.0f);
  EXPECT_EQ(map.sample_bilinear_px(1e30, -1e30, Wrap::Clamp), 4.0f);
  EXPECT_EQ(map.sample_bicubic_px(-7.0, 9.0, Wrap::Clamp), 0.0f);
}

TEST(HeightMap, RepeatWrapsAcrossBorders) {
  const HeightMap map = make_map(3, 1, 1.0, [](int x, int) { return static_cast<float>(x * x); });  // 0 1 4
  // Half-way between the last centre (2.5) and the first one wrapped (3.5).
  EXPECT_FLOAT_EQ(map.sample_bilinear_px(3.0, 0.5, Wrap::Repeat), 2.0f);
  EXPECT_FLOAT_EQ(map.sample_bilinear_px(0.0, 0.5, Wrap::Repeat), 2.0f);
  // Whole periods away, in both directions.
  EXPECT_FLOAT_EQ(map.sample_bilinear_px(1.5 + 3.0 * 1000, 0.5, Wrap::Repeat), 1.0f);
  EXPECT_FLOAT_EQ(map.sample_bilinear_px(1.5 - 3.0 * 7, 0.5 + 5.0, Wrap::Repeat), 1.0f);
  EXPECT_FLOAT_EQ(map.sample_bilinear_px(2.0 - 3.0, 0.5, Wrap::Repeat), 2.5f);
}

TEST(HeightMap, NonFiniteCoordinatesStayInsideTheGrid) {
  const HeightMap map = make_map(4, 4, 1.0, [](int x, int y) { return static_cast<float>(x + y); });
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity(), 1e300, -1e300};
  for (Wrap wrap : {Wrap::Clamp, Wrap::Repeat}) {
    for (double x : bad) {
      for (double y : bad) {
        const float s = map.sample_bilinear_px(x, y, wrap);
        EXPECT_TRUE(s >= 0.0f && s <= 6.0f);  // some sample of the grid, never a stray read
        const float c = map.sample_bicubic_px(x, y, wrap);
        EXPECT_TRUE(std::isfinite(c));
      }
    }
  }
}

TEST(HeightMap, BicubicReproducesLinearRamps) {
  const HeightMap map = make_map(8, 6, 0.5, [](int x, int y) { return 0.25f * static_cast<float>(x) - 0.5f * static_cast<float>(y) + 2.0f; });
  for (double y = 1.5; y <= 4.5; y += 0.37) {
    for (double x = 1.5; x <= 6.5; x += 0.29) {
      const double expected = 0.25 * (x - 0.5) - 0.5 * (y - 0.5) + 2.0;
      EXPECT_NEAR(map.sample_bicubic_px(x, y, Wrap::Clamp), expected, 1e-5);
      EXPECT_NEAR(map.sample_bilinear_px(x, y, Wrap::Clamp), expected, 1e-5);
      EXPECT_NEAR(map.sample_bicubic_mm(x * 0.5, y * 0.5, Wrap::Clamp), expected, 1e-5);
    }
  }
}

TEST(HeightMap, BicubicRepeatIsPeriodic) {
  const HeightMap map = make_map(5, 5, 1.0, [](int x, int y) { return static_cast<float>((x * 7 + y * 3) % 5); });
  for (double t = 0.0; t < 5.0; t += 0.43) {
    EXPECT_NEAR(map.sample_bicubic_px(t, 2.2, Wrap::Repeat), map.sample_bicubic_px(t + 5.0, 2.2 - 10.0, Wrap::Repeat),
                1e-5);
  }
}

TEST(HeightMap, SingleSampleMapSamplesEverywhere) {
  const HeightMap map = make_map(1, 1, 1.0, [](int, int) { return 3.0f; });
  EXPECT_EQ(map.sample_bilinear_px(-4.0, 17.0, Wrap::Repeat), 3.0f);
  EXPECT_EQ(map.sample_bilinear_px(0.2, 0.9, Wrap::Clamp), 3.0f);
  EXPECT_FLOAT_EQ(map.sample_bicubic_px(0.2, 0.9, Wrap::Repeat), 3.0f);
}

TEST(HeightMap, NormalizeMapsRangeToUnitExactly) {
  HeightMap map = make_map(7, 3, 1.0, [](int x, int y) { return 0.1f * static_cast<float>(x * x) - 3.3f * static_cast<float>(y); });
  normalize_to_unit_range(map);
  EXPECT_EQ(map.min(), 0.0f);
  EXPECT_EQ(map.max(), 1.0f);
  HeightMap flat = make_map(2, 2, 1.0, [](int, int) { return 5.0f; });
  normalize_to_unit_range(flat);
  EXPECT_EQ(flat.max(), 0.0f);
}

}  // namespace
}  // namespace grain
