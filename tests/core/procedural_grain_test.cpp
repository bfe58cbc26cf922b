// Tests of the procedural grains: determinism, range, seamless tiling, independence from the thread count.
#include "grain/core/procedural_grain.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace grain {
namespace {

HeightMap make(const ProceduralGrainOptions& options) {
  Result<HeightMap> made = make_procedural_grain(options);
  EXPECT_TRUE(made.ok()) << (made.ok() ? "" : made.error().message);
  return made.ok() ? std::move(made).value() : HeightMap();
}

bool same_bytes(const HeightMap& a, const HeightMap& b) {
  return a.width() == b.width() && a.height() == b.height() &&
         std::memcmp(a.samples().data(), b.samples().data(), a.pixel_count() * sizeof(float)) == 0;
}

ProceduralGrainOptions small(ProceduralGrainKind kind, std::uint64_t seed) {
  ProceduralGrainOptions o;
  o.kind = kind;
  o.size_px = 96;
  o.pixel_pitch_mm = 0.05;
  o.seed = seed;
  return o;
}

class ProceduralGrainKinds : public ::testing::TestWithParam<ProceduralGrainKind> {};

TEST_P(ProceduralGrainKinds, SameSeedGivesSameBytes) {
  const HeightMap a = make(small(GetParam(), 42));
  const HeightMap b = make(small(GetParam(), 42));
  EXPECT_TRUE(same_bytes(a, b));
}

TEST_P(ProceduralGrainKinds, DifferentSeedsDiffer) {
  const HeightMap a = make(small(GetParam(), 1));
  const HeightMap b = make(small(GetParam(), 2));
  EXPECT_FALSE(same_bytes(a, b));
}

TEST_P(ProceduralGrainKinds, HeightsSpanExactlyZeroToOne) {
  const HeightMap map = make(small(GetParam(), 7));
  EXPECT_EQ(map.width(), 96);
  EXPECT_EQ(map.height(), 96);
  EXPECT_DOUBLE_EQ(map.pixel_pitch_mm(), 0.05);
  EXPECT_EQ(map.min(), 0.0f);
  EXPECT_EQ(map.max(), 1.0f);
  for (float s : map.samples()) ASSERT_TRUE(s >= 0.0f && s <= 1.0f);
}

TEST_P(ProceduralGrainKinds, TilesSeamlessly) {
  ProceduralGrainOptions o = small(GetParam(), 5);
  o.size_px = 128;
  const HeightMap map = make(o);
  const int n = map.width();
  // Mean absolute step between horizontal / vertical neighbours inside the map, and across the wrap.
  double interior = 0.0;
  double wrap_x = 0.0;
  double wrap_y = 0.0;
  for (int y = 0; y < n; ++y) {
    for (int x = 1; x < n; ++x) interior += std::fabs(map.at(x, y) - map.at(x - 1, y));
    wrap_x += std::fabs(map.at(0, y) - map.at(n - 1, y));
    wrap_y += std::fabs(map.at(y, 0) - map.at(y, n - 1));
  }
  interior /= static_cast<double>(n) * (n - 1);
  wrap_x /= n;
  wrap_y /= n;
  EXPECT_GT(interior, 0.0);
  EXPECT_LT(wrap_x, 2.0 * interior);
  EXPECT_LT(wrap_y, 2.0 * interior);
}

TEST_P(ProceduralGrainKinds, OneAndTwoThreadsGiveSameBytes) {
  ProceduralGrainOptions o = small(GetParam(), 11);
  o.size_px = 160;
  HeightMap one;
  HeightMap two;
  tbb::task_arena(1).execute([&] { one = make(o); });
  tbb::task_arena(2).execute([&] { two = make(o); });
  EXPECT_TRUE(same_bytes(one, two));
}

INSTANTIATE_TEST_SUITE_P(ProceduralGrain, ProceduralGrainKinds,
                         ::testing::Values(ProceduralGrainKind::Leather, ProceduralGrainKind::Cells),
                         [](const auto& param_info) { return std::string(procedural_grain_kind_name(param_info.param)); });

// Number of 4-connected regions above 0.5 (the cell plateaus of the Cells kind), wrapping at the borders.
int count_plateaus(const HeightMap& m) {
  const int w = m.width();
  const int h = m.height();
  std::vector<int> label(m.pixel_count(), -1);
  std::vector<int> stack;
  int regions = 0;
  for (int start = 0; start < w * h; ++start) {
    if (label[start] >= 0 || m.samples()[start] < 0.5f) continue;
    label[start] = regions;
    stack.push_back(start);
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      const int x = p % w;
      const int y = p / w;
      const int next[4] = {y * w + (x + 1) % w, y * w + (x + w - 1) % w, ((y + 1) % h) * w + x,
                           ((y + h - 1) % h) * w + x};
      for (int q : next) {
        if (label[q] < 0 && m.samples()[q] >= 0.5f) {
          label[q] = regions;
          stack.push_back(q);
        }
      }
    }
    ++regions;
  }
  return regions;
}

TEST(ProceduralGrain, CellCountFollowsPhysicalCellSize) {
  // A 12 mm square: 1 mm cells give 12 x 12 = 144 cells, 0.5 mm cells 576, at the same pitch.
  ProceduralGrainOptions coarse = small(ProceduralGrainKind::Cells, 3);
  coarse.size_px = 240;
  coarse.cell_size_mm = 1.0;
  ProceduralGrainOptions fine = coarse;
  fine.cell_size_mm = 0.5;
  // A sliver cell may vanish or split at the pixel scale: allow 2 %.
  EXPECT_NEAR(count_plateaus(make(coarse)), 144, 3);
  EXPECT_NEAR(count_plateaus(make(fine)), 576, 12);
}

TEST(ProceduralGrain, SameAreaAtFinerPitchKeepsTheCellCount) {
  // The same 10 mm square at 0.05 and at 0.025 mm/px: the lattice (and so the pattern) is the same; the finer
  // map resampled at the coarse pixel centres matches closely.
  ProceduralGrainOptions coarse = small(ProceduralGrainKind::Cells, 9);
  coarse.size_px = 200;
  ProceduralGrainOptions fine = coarse;
  fine.size_px = 400;
  fine.pixel_pitch_mm = 0.025;
  const HeightMap a = make(coarse);
  const HeightMap b = make(fine);
  double diff = 0.0;
  for (int y = 0; y < a.height(); ++y) {
    for (int x = 0; x < a.width(); ++x) {
      const double u = (x + 0.5) * a.pixel_pitch_mm();
      const double v = (y + 0.5) * a.pixel_pitch_mm();
      diff += std::fabs(a.at(x, y) - b.sample_bilinear_mm(u, v, Wrap::Repeat));
    }
  }
  diff /= static_cast<double>(a.pixel_count());
  EXPECT_LT(diff, 0.05);
}

TEST(ProceduralGrain, RejectsBadOptions) {
  ProceduralGrainOptions o;
  o.size_px = 0;
  EXPECT_EQ(make_procedural_grain(o).error().code, ErrorCode::InvalidArgument);
  o.size_px = ProceduralGrainOptions::kMaxSizePx + 1;
  EXPECT_EQ(make_procedural_grain(o).error().code, ErrorCode::InvalidArgument);
  o = ProceduralGrainOptions();
  o.pixel_pitch_mm = 0.0;
  EXPECT_EQ(make_procedural_grain(o).error().code, ErrorCode::InvalidArgument);
  o = ProceduralGrainOptions();
  o.cell_size_mm = std::numeric_limits<double>::infinity();
  EXPECT_EQ(make_procedural_grain(o).error().code, ErrorCode::InvalidArgument);
}

TEST(ProceduralGrain, KindNamesRoundTrip) {
  for (ProceduralGrainKind kind : {ProceduralGrainKind::Leather, ProceduralGrainKind::Cells}) {
    EXPECT_EQ(parse_procedural_grain_kind(procedural_grain_kind_name(kind)), kind);
  }
  EXPECT_FALSE(parse_procedural_grain_kind("marble").has_value());
}

}  // namespace
}  // namespace grain
