// merge_charts: charts grow while their normals fit the cone, the largest chart first and along smooth borders before
// creases, refused pairs stay apart, atoms without normals join, a chart squeezed between two others is dissolved
// into them, and the result does not depend on the border order.
#include "grain/core/chart_merge.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "grain/core/union_find.hpp"

namespace grain {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A unit normal tilted from +Z by `degrees` towards +X.
Vec3d tilted(double degrees) { return {std::sin(degrees * kDeg), 0.0, std::cos(degrees * kDeg)}; }

ChartMergeOptions within(double half_angle_deg) {
  ChartMergeOptions o;
  o.max_half_angle_rad = half_angle_deg * kDeg;
  return o;
}

TEST(ChartMerge, AtomsMergeWhileTheirNormalsFitTheCone) {
  // A strip of atoms whose normals turn by 11° each: a 15° half angle holds three neighbours (a 22° fan), not four.
  std::vector<std::vector<Vec3d>> normals;
  for (int i = 0; i < 6; ++i) normals.push_back({tilted(11.0 * i)});
  const std::vector<std::int64_t> area(6, 100);
  std::vector<ChartBorder> borders;
  for (std::uint32_t i = 0; i + 1 < 6; ++i) borders.push_back({i, i + 1, 10, 0});
  const ChartMergeResult r = merge_charts(area, normals, borders, within(15));
  EXPECT_EQ(r.chart_of_atom, (std::vector<std::uint32_t>{0, 0, 0, 3, 3, 3}));
  EXPECT_EQ(r.merges, 4u);
  EXPECT_GT(r.rejected, 0u);
  // A cone too narrow for any pair keeps every atom apart.
  const ChartMergeResult none = merge_charts(area, normals, borders, within(5.4));
  EXPECT_EQ(none.merges, 0u);
  for (std::uint32_t i = 0; i < 6; ++i) EXPECT_EQ(none.chart_of_atom[i], i);
}

TEST(ChartMerge, TheLargestChartGrowsFirstAlongItsSmoothBorder) {
  // 1 is the largest; it fits with 0 and with 2 but not with both. It shares a smooth border with 0 and a longer
  // crease border with 2: the smooth one goes first, so the crease stays a border.
  const std::vector<std::vector<Vec3d>> normals{{tilted(-12)}, {tilted(0)}, {tilted(12)}};
  const std::vector<std::int64_t> area{10, 1000, 10};
  const std::vector<ChartBorder> borders{{0, 1, 10, 0}, {1, 2, 50, 50}};
  const ChartMergeResult r = merge_charts(area, normals, borders, within(10));
  EXPECT_EQ(r.chart_of_atom, (std::vector<std::uint32_t>{0, 0, 2}));
  // Without the crease the longer border wins.
  const std::vector<ChartBorder> smooth{{0, 1, 10, 0}, {1, 2, 50, 0}};
  EXPECT_EQ(merge_charts(area, normals, smooth, within(10)).chart_of_atom, (std::vector<std::uint32_t>{0, 1, 1}));
}

TEST(ChartMerge, AChartSqueezedBetweenTwoIsDissolvedIntoThem) {
  // A strip 0-1-2-3 turning by 4° an atom. The two large middle atoms merge first (a 2° cone); the union then fits
  // with neither small end (4° > 3.5°), so growth leaves three charts. Each middle atom fits with its end: dissolving
  // the middle chart leaves two.
  const std::vector<std::vector<Vec3d>> normals{{tilted(0)}, {tilted(4)}, {tilted(8)}, {tilted(12)}};
  const std::vector<std::int64_t> area{100, 2000, 1500, 100};
  const std::vector<ChartBorder> borders{{0, 1, 10, 0}, {1, 2, 50, 0}, {2, 3, 10, 0}};
  ChartMergeOptions grow_only = within(3.5);
  grow_only.dissolve = false;
  const ChartMergeResult grown = merge_charts(area, normals, borders, grow_only);
  EXPECT_EQ(grown.chart_of_atom, (std::vector<std::uint32_t>{0, 1, 1, 3}));
  EXPECT_EQ(grown.dissolved, 0u);
  const ChartMergeResult r = merge_charts(area, normals, borders, within(3.5));
  EXPECT_EQ(r.chart_of_atom, (std::vector<std::uint32_t>{0, 0, 2, 2}));
  EXPECT_EQ(r.dissolved, 1u);
  // A chart goes whole or not at all: with the far end too steep for atom 2, nothing is dissolved.
  const std::vector<std::vector<Vec3d>> steep{{tilted(0)}, {tilted(4)}, {tilted(8)}, {tilted(13)}};
  EXPECT_EQ(merge_charts(area, steep, borders, within(2.4)).chart_of_atom, (std::vector<std::uint32_t>{0, 1, 1, 3}));
}

TEST(ChartMerge, AnAtomWithoutNormalsJoinsAndIsolatedAtomsStay) {
  const std::vector<std::vector<Vec3d>> normals{{tilted(0)}, {}, {tilted(5)}, {tilted(0)}};
  const std::vector<std::int64_t> area{100, 0, 100, 100};
  const std::vector<ChartBorder> borders{{0, 1, 1, 0}, {1, 2, 1, 0}};
  const ChartMergeResult r = merge_charts(area, normals, borders, within(10));
  EXPECT_EQ(r.chart_of_atom, (std::vector<std::uint32_t>{0, 0, 0, 3}));
}

TEST(ChartMerge, TheResultDoesNotDependOnTheOrderOfTheBorders) {
  // A 5 x 5 grid of atoms whose normals vary smoothly; borders listed forwards, backwards and split in two.
  std::vector<std::vector<Vec3d>> normals;
  std::vector<std::int64_t> area;
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 5; ++x) {
      normals.push_back({normalized(Vec3d{0.12 * x, 0.09 * y + 0.01 * x * y, 1.0})});
      area.push_back(100 + 7 * ((x * 3 + y * 5) % 4));
    }
  }
  std::vector<ChartBorder> borders;
  for (std::uint32_t y = 0; y < 5; ++y) {
    for (std::uint32_t x = 0; x < 5; ++x) {
      if (x + 1 < 5) borders.push_back({y * 5 + x, y * 5 + x + 1, 10 + x, (x == 2) ? 10 + x : 0});
      if (y + 1 < 5) borders.push_back({y * 5 + x, (y + 1) * 5 + x, 12, 0});
    }
  }
  const ChartMergeResult forwards = merge_charts(area, normals, borders, within(9));
  std::vector<ChartBorder> reversed(borders.rbegin(), borders.rend());
  for (ChartBorder& b : reversed) std::swap(b.a, b.b);
  std::vector<ChartBorder> halves;
  for (const ChartBorder& b : borders) {
    halves.push_back({b.a, b.b, b.length / 2, b.crease_length / 2});
    halves.push_back({b.b, b.a, b.length - b.length / 2, b.crease_length - b.crease_length / 2});
  }
  EXPECT_EQ(merge_charts(area, normals, reversed, within(9)).chart_of_atom, forwards.chart_of_atom);
  EXPECT_EQ(merge_charts(area, normals, halves, within(9)).chart_of_atom, forwards.chart_of_atom);
  EXPECT_GT(forwards.merges, 5u);
  EXPECT_LT(forwards.merges, 24u);
  // Every chart is connected through its own borders.
  UnionFind joined(normals.size());
  for (const ChartBorder& b : borders) {
    if (forwards.chart_of_atom[b.a] == forwards.chart_of_atom[b.b]) joined.unite(b.a, b.b);
  }
  for (std::uint32_t a = 0; a < normals.size(); ++a) {
    EXPECT_EQ(joined.find(a), joined.find(forwards.chart_of_atom[a])) << "atom " << a;
  }
  // Every chart's normals fit the bound.
  for (std::uint32_t c = 0; c < normals.size(); ++c) {
    std::vector<Vec3d> members;
    for (std::uint32_t a = 0; a < normals.size(); ++a) {
      if (forwards.chart_of_atom[a] == c) members.push_back(normals[a][0]);
    }
    if (members.empty()) continue;
    const auto cone = smallest_enclosing_cone(members);
    ASSERT_TRUE(cone.has_value());
    EXPECT_LE(cone->half_angle_rad, 9 * kDeg + 1e-12) << "chart " << c;
  }
}

}  // namespace
}  // namespace grain
