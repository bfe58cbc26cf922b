// Planar mesh quilting (element_quilting.hpp) and its private pieces: the paper's claims as invariants (rigid
// copies or recorded merges, matching beats random, density kept, no two elements touching), determinism, the
// merge of two elements and the distance of the matching.
#include "grain/core/element_quilting.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>

#include "../../core/src/element_field.hpp"
#include "../../core/src/element_merge.hpp"
#include "support/sanitizers.hpp"

namespace grain {
namespace {

Swatch test_swatch(SwatchKind kind, std::uint64_t seed = 3) {
  auto swatch = make_swatch({.kind = kind, .pitch_mm = 2.0, .jitter = 0.25, .seed = seed});
  EXPECT_TRUE(swatch.ok());
  return swatch.value();
}

ElementQuiltingResult quilt(const Swatch& swatch, Vec2d size, std::uint64_t seed = 1) {
  auto result = quilt_elements(swatch, {.size = size, .seed = seed, .is_cancelled = {}});
  EXPECT_TRUE(result.ok()) << (result.ok() ? "" : result.error().message);
  return result.ok() ? result.value() : ElementQuiltingResult{};
}

bool same_geometry(const SwatchElement& a, const SwatchElement& b) {
  return a.positions == b.positions && a.triangles == b.triangles;
}

SwatchElement moved_copy(const SwatchElement& e, Vec2d t) {
  SwatchElement out = e;
  for (Vec3f& p : out.positions) {
    p.x = static_cast<float>(static_cast<double>(p.x) + t.x);
    p.y = static_cast<float>(static_cast<double>(p.y) + t.y);
  }
  return out;
}

Swatch small_swatch(SwatchKind kind) {
  auto swatch = make_swatch({.kind = kind, .pitch_mm = 2.0, .jitter = 0.25, .seed = 3, .size = {16, 16}});
  EXPECT_TRUE(swatch.ok());
  return swatch.value();
}

class EveryKind : public ::testing::TestWithParam<SwatchKind> {};

// The structural claims hold on any output; under the sanitizers a small one keeps the suite fast.
TEST_P(EveryKind, EveryElementIsARigidCopyOrARecordedMergeAndNoTwoOverlap) {
  const Swatch swatch = test::kUnderAddressSanitizer ? small_swatch(GetParam()) : test_swatch(GetParam());
  const ElementQuiltingResult r = quilt(swatch, test::kUnderAddressSanitizer ? Vec2d{10, 8} : Vec2d{32, 24});
  ASSERT_FALSE(r.elements.empty());
  std::size_t merges = 0;
  for (const QuiltedElement& e : r.elements) {
    ASSERT_FALSE(e.sources.empty());
    if (!e.is_merge()) {
      const ElementSource& s = e.sources.front();
      ASSERT_LT(s.element, swatch.elements.size());
      EXPECT_TRUE(same_geometry(e.mesh, moved_copy(swatch.elements[s.element], s.translation)));
    } else {
      ++merges;
      const ElementShape shape = measure_element(e.mesh);
      EXPECT_TRUE(shape.is_closed);
      EXPECT_TRUE(shape.is_height_field);
    }
  }
  EXPECT_LE(merges, r.report.merged);  // a merge may later give way or merge again
  std::vector<ElementShape> shapes;
  for (const QuiltedElement& e : r.elements) shapes.push_back(measure_element(e.mesh));
  for (std::size_t a = 0; a < shapes.size(); ++a) {
    for (std::size_t b = a + 1; b < shapes.size(); ++b) {
      if (shapes[a].bbox_max.x < shapes[b].bbox_min.x || shapes[b].bbox_max.x < shapes[a].bbox_min.x ||
          shapes[a].bbox_max.y < shapes[b].bbox_min.y || shapes[b].bbox_max.y < shapes[a].bbox_min.y) {
        continue;
      }
      EXPECT_FALSE(convex_polygons_overlap(shapes[a].footprint, shapes[b].footprint)) << a << " and " << b;
    }
  }
}

// The statistical claims need an output of some hundreds of elements: the Release suite checks them.
TEST_P(EveryKind, ChosenTranslationsMismatchAtMostHalfOfRandomOnesAndTheDensityStaysWithinTenPercent) {
  if (test::kUnderAddressSanitizer) GTEST_SKIP() << "a statistical claim on a large output; the Release suite checks it";
  const ElementQuiltingResult r = quilt(test_swatch(GetParam()), {32, 24});
  ASSERT_GT(r.report.matched_steps, 10u);
  EXPECT_GT(r.report.random_mismatch_mean, 0.0);
  EXPECT_LE(r.report.chosen_mismatch_mean, 0.5 * r.report.random_mismatch_mean)
      << "chosen " << r.report.chosen_mismatch_mean << " random " << r.report.random_mismatch_mean;
  const double ratio = r.report.output_density_per_mm2 / r.report.swatch_density_per_mm2;
  EXPECT_NEAR(ratio, 1.0, 0.10) << "census copied " << r.report.copied << " replaced " << r.report.replaced << " kept "
                                << r.report.kept << " merged " << r.report.merged << " dropped " << r.report.dropped;
}

INSTANTIATE_TEST_SUITE_P(ElementQuilting, EveryKind,
                         ::testing::Values(SwatchKind::Studs, SwatchKind::Domes, SwatchKind::Hex, SwatchKind::Knurl,
                                           SwatchKind::Stitches),
                         [](const auto& param_info) { return std::string(swatch_kind_name(param_info.param)); });

TEST(ElementQuilting, GivesTheSameElementsAtAnyThreadCount) {
  const Swatch swatch = small_swatch(SwatchKind::Domes);
  ElementQuiltingResult one, two;
  tbb::task_arena(1).execute([&] { one = quilt(swatch, {12, 12}, 7); });
  tbb::task_arena(2).execute([&] { two = quilt(swatch, {12, 12}, 7); });
  ASSERT_EQ(one.elements.size(), two.elements.size());
  for (std::size_t k = 0; k < one.elements.size(); ++k) {
    EXPECT_TRUE(same_geometry(one.elements[k].mesh, two.elements[k].mesh)) << k;
    EXPECT_EQ(one.elements[k].sources, two.elements[k].sources) << k;
  }
}

TEST(ElementQuilting, AnotherSeedGivesAnotherLayout) {
  const Swatch swatch = small_swatch(SwatchKind::Studs);
  const ElementQuiltingResult a = quilt(swatch, {10, 10}, 1), b = quilt(swatch, {10, 10}, 2);
  ASSERT_FALSE(a.elements.empty());
  ASSERT_FALSE(b.elements.empty());
  EXPECT_NE(a.elements.front().sources, b.elements.front().sources);
}

TEST(ElementQuilting, RefusesBadOptions) {
  const Swatch swatch = test_swatch(SwatchKind::Studs);
  EXPECT_EQ(quilt_elements(swatch, {.size = {0, 10}, .is_cancelled = {}}).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(quilt_elements(swatch, {.size = {10, 10}, .tolerance = -1, .is_cancelled = {}}).error().code, ErrorCode::InvalidArgument);
  const auto too_coarse = quilt_elements(swatch, {.size = {10, 10}, .cell_mm = 10, .is_cancelled = {}});
  ASSERT_FALSE(too_coarse.ok());
  EXPECT_NE(too_coarse.error().message.find("3 cells"), std::string::npos) << too_coarse.error().message;
  EXPECT_EQ(quilt_elements(Swatch{{}, {0, 0}, {10, 10}}, {.size = {10, 10}, .is_cancelled = {}}).error().code, ErrorCode::InvalidArgument);
}

TEST(ElementQuilting, StopsWhenCancelled) {
  const auto r = quilt_elements(small_swatch(SwatchKind::Studs), {.size = {20, 20}, .is_cancelled = [] { return true; }});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::Cancelled);
}

TEST(ElementMerge, TwoOverlappingElementsBecomeOneClosedHeightFieldOverTheirUnion) {
  const Swatch swatch = test_swatch(SwatchKind::Domes);
  const SwatchElement& a = swatch.elements[0];
  const SwatchElement b = moved_copy(a, {0.4, 0.1});
  auto merged = element_detail::merge_elements(a, b);
  ASSERT_TRUE(merged.ok()) << merged.error().message;
  const ElementShape m = measure_element(merged.value());
  const ElementShape sa = measure_element(a), sb = measure_element(b);
  EXPECT_TRUE(m.is_closed);
  EXPECT_TRUE(m.is_height_field);
  EXPECT_TRUE(m.stands_on_base);
  EXPECT_GT(m.footprint_area_mm2, sa.footprint_area_mm2);
  EXPECT_LT(m.footprint_area_mm2, sa.footprint_area_mm2 + sb.footprint_area_mm2);
  EXPECT_LE(m.height_mm, std::max(sa.height_mm, sb.height_mm) + 1e-6);
  EXPECT_GT(m.height_mm, 0.8 * std::min(sa.height_mm, sb.height_mm));
}

// --deform (patent-claimed, off by default): a pair is aligned before its merge, its footprint's centre and area
// becoming its partner's; without it nothing is aligned.
TEST(ElementMerge, AlignmentMovesAndScalesTheFootprintOntoThePartnersAndKeepsTheHeights) {
  const Swatch swatch = test_swatch(SwatchKind::Domes);
  const SwatchElement& target = swatch.elements[0];
  const SwatchElement moving = moved_copy(swatch.elements[1], {0.3, -0.2});
  const SwatchElement aligned = element_detail::aligned_to(moving, target);
  const ElementShape a = measure_element(aligned), t = measure_element(target), m = measure_element(moving);
  EXPECT_NEAR(a.centre.x, t.centre.x, 1e-4);
  EXPECT_NEAR(a.centre.y, t.centre.y, 1e-4);
  EXPECT_NEAR(a.footprint_area_mm2, t.footprint_area_mm2, 1e-3 * t.footprint_area_mm2);
  EXPECT_EQ(a.height_mm, m.height_mm);
  EXPECT_TRUE(a.is_closed);
}

TEST(ElementQuilting, DeformAlignsEveryMergedPairAndIsOffByDefault) {
  const Swatch swatch = test::kUnderAddressSanitizer ? small_swatch(SwatchKind::Domes) : test_swatch(SwatchKind::Domes);
  const Vec2d size = test::kUnderAddressSanitizer ? Vec2d{10, 8} : Vec2d{32, 24};
  EXPECT_FALSE(ElementQuiltingOptions{}.deform);
  const ElementQuiltingResult off = quilt(swatch, size, 3);
  EXPECT_EQ(off.report.aligned, 0u);
  auto on = quilt_elements(swatch, {.size = size, .seed = 3, .deform = true, .is_cancelled = {}});
  ASSERT_TRUE(on.ok()) << on.error().message;
  EXPECT_EQ(on.value().report.aligned, on.value().report.merged);
  for (std::size_t a = 0; a < on.value().elements.size(); ++a) {
    const ElementShape sa = measure_element(on.value().elements[a].mesh);
    EXPECT_TRUE(sa.is_closed);
    for (std::size_t b = a + 1; b < on.value().elements.size(); ++b) {
      EXPECT_FALSE(convex_polygons_overlap(sa.footprint, measure_element(on.value().elements[b].mesh).footprint));
    }
  }
}

TEST(ElementMerge, RefusesElementsThatDoNotMeet) {
  const Swatch swatch = test_swatch(SwatchKind::Studs);
  const auto r = element_detail::merge_elements(swatch.elements[0], moved_copy(swatch.elements[0], {50, 0}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
}

TEST(ElementField, PointTriangleDistanceMatchesDenseSampling) {
  const Vec3d a{0, 0, 0}, b{2, 0, 0}, c{0, 1, 0.5};
  const Vec3d points[] = {{0.3, 0.2, 1}, {3, 3, 0}, {-1, -1, -1}, {1, -0.5, 0.2}, {0.5, 0.4, 0.2}};
  for (Vec3d p : points) {
    double best = 1e300;
    for (int i = 0; i <= 400; ++i) {
      for (int j = 0; i + j <= 400; ++j) {
        const Vec3d q = a + (b - a) * (i / 400.0) + (c - a) * (j / 400.0);
        best = std::min(best, dot(p - q, p - q));
      }
    }
    EXPECT_NEAR(std::sqrt(element_detail::point_triangle_distance2(p, a, b, c)), std::sqrt(best), 5e-3);
  }
}

TEST(ElementField, AVoxelHoldsTheNearestFaceWithinTheClamp) {
  element_detail::DistanceField field({.origin = {0, 0, 0}, .count = {10, 10, 10}, .step = {0.1, 0.1, 0.1}, .clamp_mm = 0.3});
  field.rasterise({0, 0, 0.5}, {1, 0, 0.5}, {0, 1, 0.5}, {0, 0, 1});
  const auto near = field.at({0.22, 0.22, 0.62});  // voxel centre (0.25, 0.25, 0.65): 0.15 above the face
  EXPECT_NEAR(near.distance, 0.15, 1e-6);
  EXPECT_GT(near.normal.z, 0.99);
  EXPECT_NEAR(field.at({0.25, 0.25, 0.95}).distance, 0.3, 1e-6);  // beyond the clamp
  EXPECT_NEAR(field.at({5, 5, 5}).distance, 0.3, 1e-6);          // outside the box
  field.clear({0, 0}, {10, 10});
  EXPECT_NEAR(field.at({0.22, 0.22, 0.62}).distance, 0.3, 1e-6);
}

}  // namespace
}  // namespace grain
