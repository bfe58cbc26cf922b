// --grain-angle and --grain-scale: a striped texture on a flat plate runs along the region's u axis, across it
// when turned by 90 degrees, and with half as many stripes when scaled by 2; the plan records both.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "grain/io/height_map_io.hpp"
#include "grain/streaming/plan.hpp"
#include "streaming/ingest_test_util.hpp"
#include "streaming/stage_test_util.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

constexpr double kPixelMm = 0.1;
constexpr int kStripePx = 16;  // stripes across the texture's x: 1.6 mm a period at scale 1

std::filesystem::path write_stripes(const std::filesystem::path& dir) {
  auto map = HeightMap::create(64, 64, kPixelMm);
  EXPECT_TRUE(map.ok());
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      map.value().at(x, y) = static_cast<float>(0.5 + 0.5 * std::sin(2 * std::numbers::pi * (x + 0.5) / kStripePx));
    }
  }
  const auto path = dir / "stripes.exr";
  EXPECT_TRUE(io::write_height_map(path, map.value()).ok());
  return path;
}

struct Sampled {
  PlanRecord plan;
  HeightMap texture;
  double height(Vec3d p) const { return plan_height(plan, texture, 0, std::nullopt, vec_cast<float>(p)); }
};

Sampled planned(const std::filesystem::path& work, const std::filesystem::path& texture, double angle, double scale) {
  PlanOptions o;
  o.work_dir = work;
  o.texture = texture;
  o.pixel_size_mm = kPixelMm;
  o.texture_tiles = true;
  o.grain_angle_deg = angle;
  o.grain_scale = scale;
  o.memory_budget_bytes = kMinPlanMemoryBytes;
  auto r = plan_quilting(o);
  EXPECT_TRUE(r.ok()) << r.error().message;
  auto tex = read_plan_texture(work, r.value().record);
  EXPECT_TRUE(tex.ok());
  return {r.value().record, std::move(tex).value()};
}

// Along the line from the plate's centre in direction `along` (10 mm): the range of heights and the number of
// times it crosses the stripes' middle.
std::pair<double, int> along_line(const Sampled& s, Vec3d along) {
  double lo = 1e9, hi = -1e9;
  int crossings = 0;
  bool last_above = false;
  for (int k = 0; k <= 1000; ++k) {
    const double h = s.height(Vec3d{10, 10, 0} + along * (-5 + 0.01 * k));
    lo = std::min(lo, h), hi = std::max(hi, h);
    if (k > 0 && (h >= 0.5) != last_above) ++crossings;
    last_above = h >= 0.5;
  }
  return {hi - lo, crossings};
}

TEST(GrainFrame, TheAngleTurnsAndTheScaleStretchesTheGrainInTheRegionsPlane) {
  const ScratchDir dir;
  write_stl(dir / "plate.stl", flat_grid(40, 40, 0.5f));
  ingest_and_normals(dir / "plate.stl", dir / "w", kMinTileTriangles, 2);
  const auto texture = write_stripes(dir.path());

  const Sampled plain = planned(dir / "w", texture, 0, 1);
  ASSERT_EQ(plain.plan.regions.size(), 1u);
  const Vec3d u = plain.plan.regions[0].u, v = plain.plan.regions[0].v;
  const auto [u_range, u_crossings] = along_line(plain, u);
  const auto [v_range, v_crossings] = along_line(plain, v);
  EXPECT_GT(u_range, 0.9);  // the stripes vary along u ...
  EXPECT_LT(v_range, 1e-6);  // ... and not along v
  EXPECT_NEAR(u_crossings, 2 * 10 / (kStripePx * kPixelMm), 1.5);

  const Sampled turned = planned(dir / "w", texture, 90, 1);
  EXPECT_EQ(turned.plan.parameters.grain_angle_deg, 90);
  EXPECT_LT(along_line(turned, u).first, 1e-5);
  EXPECT_GT(along_line(turned, v).first, 0.9);
  EXPECT_NEAR(along_line(turned, v).second, u_crossings, 1.5);

  const Sampled scaled = planned(dir / "w", texture, 0, 2);
  EXPECT_EQ(scaled.plan.parameters.grain_scale, 2);
  EXPECT_DOUBLE_EQ(scaled.plan.parameters.pixel_size_mm, 2 * kPixelMm);
  EXPECT_NEAR(along_line(scaled, u).second, u_crossings / 2.0, 1.5);

  // 30 degrees: the stripes now vary along both axes, most along the turned u.
  const Sampled thirty = planned(dir / "w", texture, 30, 1);
  const double c = std::cos(std::numbers::pi / 6), s = std::sin(std::numbers::pi / 6);
  EXPECT_LT(along_line(thirty, v * c - u * s).first, 1e-5);
  EXPECT_GT(along_line(thirty, u * c + v * s).first, 0.9);
}

TEST(GrainFrame, RefusesAnAngleOrScaleOutOfRange) {
  for (const auto& [angle, scale, key] : {std::tuple{400.0, 1.0, "`grain_angle_deg`"},
                                          std::tuple{std::nan(""), 1.0, "`grain_angle_deg`"},
                                          std::tuple{0.0, 0.0, "`grain_scale`"},
                                          std::tuple{0.0, -2.0, "`grain_scale`"}}) {
    PlanOptions o;
    o.work_dir = "/nonexistent";
    o.texture = "t.exr";
    o.pixel_size_mm = kPixelMm;
    o.grain_angle_deg = angle;
    o.grain_scale = scale;
    auto r = plan_quilting(o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find(key), std::string::npos) << r.error().message;
  }
}

}  // namespace
}  // namespace grain::streaming
