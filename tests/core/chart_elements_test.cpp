// Mesh quilting over one chart (chart_elements.hpp): the raster does not depend on the order of its triangles, the
// windows' elements are whole, apart and over the surface, the bounds refuse what they must, the elements' height
// images, and the displacement with an element.
#include "grain/core/chart_elements.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "grain/core/displacement.hpp"
#include "support/sanitizers.hpp"

namespace grain {
namespace {

// A plane z = slope * x over [0, w] x [0, h] in triangles of `pitch` (chart coordinates: x, y, depth).
std::vector<std::array<Vec3d, 3>> plane(double w, double h, double pitch, double slope = 0) {
  std::vector<std::array<Vec3d, 3>> out;
  const auto p = [&](int i, int j) { return Vec3d{i * pitch, j * pitch, slope * i * pitch}; };
  for (int j = 0; j < static_cast<int>(std::round(h / pitch)); ++j) {
    for (int i = 0; i < static_cast<int>(std::round(w / pitch)); ++i) {
      out.push_back({p(i, j), p(i + 1, j), p(i + 1, j + 1)});
      out.push_back({p(i, j), p(i + 1, j + 1), p(i, j + 1)});
    }
  }
  return out;
}

ChartRaster raster_of(const std::vector<std::array<Vec3d, 3>>& triangles, Vec2d lo, Vec2d hi, double step,
                      double allowed = 1e9) {
  auto r = ChartRaster::create(lo, hi, step, 1u << 24);
  EXPECT_TRUE(r.ok());
  for (const auto& t : triangles) r.value().add_triangle(t, true, 1.0, allowed);
  return std::move(r).value();
}

Swatch studs(double pitch = 2.0) {
  auto s = make_swatch({.kind = SwatchKind::Studs, .pitch_mm = pitch, .jitter = 0.25, .seed = 3});
  EXPECT_TRUE(s.ok());
  return std::move(s).value();
}

TEST(ChartRaster, IsTheSameWhateverTheOrderOfItsTriangles) {
  std::vector<std::array<Vec3d, 3>> triangles = plane(10, 8, 0.5, 0.1);
  const ChartRaster a = raster_of(triangles, {-1, -1}, {11, 9}, 0.25);
  std::reverse(triangles.begin(), triangles.end());
  for (auto& t : triangles) std::rotate(t.begin(), t.begin() + 1, t.end());
  const ChartRaster b = raster_of(triangles, {-1, -1}, {11, 9}, 0.25);
  std::uint64_t covered = 0, own = 0;
  for (std::int64_t j = 0; j < a.ny(); ++j) {
    for (std::int64_t i = 0; i < a.nx(); ++i) {
      const ChartRaster::Cell &x = a.cell(i, j), &y = b.cell(i, j);
      EXPECT_EQ(x.depth_min, y.depth_min);
      EXPECT_EQ(x.depth_max, y.depth_max);
      EXPECT_EQ(x.own, y.own);
      covered += x.covered();
      own += x.own;
    }
  }
  EXPECT_EQ(covered, 40u * 32u);  // the cells whose centres lie in [0, 10] x [0, 8]
  EXPECT_EQ(own, covered);
  const ChartRaster::Cell* c = a.at({5.1, 4.1});
  ASSERT_NE(c, nullptr);
  EXPECT_NEAR(c->depth_min, 0.1 * 5.125, 1e-5);  // the plane's depth at the cell centre
  EXPECT_EQ(a.at({-5, 0}), nullptr);
}

TEST(ChartRaster, RefusesABadStepAndTooManyCells) {
  EXPECT_EQ(ChartRaster::create({0, 0}, {1, 1}, 0, 100).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(ChartRaster::create({0, 0}, {0, 1}, 0.1, 100).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(ChartRaster::create({0, 0}, {10, 10}, 0.1, 100).error().code, ErrorCode::TooLarge);
}

// Every placed element: a rigid copy of its swatch element (or a merge), its footprint over covered cells, apart.
void expect_whole_and_apart(const ChartQuiltingResult& r, const Swatch& swatch, const ChartRaster& raster) {
  for (std::size_t a = 0; a < r.elements.size(); ++a) {
    const ChartElement& e = r.elements[a];
    if (!e.element.is_merge()) {
      const ElementSource& s = e.element.sources.front();
      const SwatchElement& original = swatch.elements[s.element];
      ASSERT_EQ(e.element.mesh.positions.size(), original.positions.size());
      for (std::size_t k = 0; k < original.positions.size(); ++k) {
        EXPECT_NEAR(e.element.mesh.positions[k].x, original.positions[k].x + s.translation.x, 1e-4);
        EXPECT_NEAR(e.element.mesh.positions[k].y, original.positions[k].y + s.translation.y, 1e-4);
        EXPECT_EQ(e.element.mesh.positions[k].z, original.positions[k].z);
      }
    }
    for (Vec2d p : e.shape.footprint) {
      const ChartRaster::Cell* c = raster.at(p);
      ASSERT_NE(c, nullptr);
      EXPECT_TRUE(c->covered());
    }
    for (std::size_t b = a + 1; b < r.elements.size(); ++b) {
      EXPECT_FALSE(convex_polygons_overlap(e.shape.footprint, r.elements[b].shape.footprint)) << a << " " << b;
    }
  }
}

TEST(ChartQuilting, FillsAFlatChartWithWholeElementsApartAndAtTheSwatchsDensity) {
  const Swatch swatch = studs();
  auto prepared = PreparedSwatch::create(swatch);
  ASSERT_TRUE(prepared.ok());
  const double side = test::kUnderAddressSanitizer ? 16 : 40;
  const ChartRaster raster = raster_of(plane(side, side, 1.0), {-4, -4}, {side + 4, side + 4}, 0.5);
  auto result = quilt_chart(prepared.value(), raster, {}, {.window_area_mm2 = 225, .seed = 5});
  ASSERT_TRUE(result.ok()) << result.error().message;
  const ChartQuiltingResult& r = result.value();
  EXPECT_GT(r.report.windows, test::kUnderAddressSanitizer ? 1u : 4u);
  expect_whole_and_apart(r, swatch, raster);
  EXPECT_EQ(r.report.refused_distortion + r.report.refused_draft + r.report.refused_uneven, 0u);
  // Density a spacing inside the edges against the swatch's.
  const double spacing = element_spacing_mm(swatch);
  std::uint64_t inside = 0;
  for (const ChartElement& e : r.elements) {
    inside += e.shape.centre.x > spacing && e.shape.centre.x < side - spacing && e.shape.centre.y > spacing &&
              e.shape.centre.y < side - spacing;
  }
  const double density = static_cast<double>(inside) / ((side - 2 * spacing) * (side - 2 * spacing));
  const double swatch_density = 1 / (spacing * spacing);
  if (!test::kUnderAddressSanitizer) {
    EXPECT_NEAR(density / swatch_density, 1.0, 0.15);
  }
  EXPECT_GT(r.report.matched_steps, 0u);
  EXPECT_LT(r.report.chosen_mismatch_sum, 0.5 * r.report.random_mismatch_sum);
}

TEST(ChartQuilting, RefusesElementsTallerThanTheDraftAllowsAndThoseOverAStep) {
  const Swatch swatch = studs();
  auto prepared = PreparedSwatch::create(swatch);
  ASSERT_TRUE(prepared.ok());
  // The draft allows 0.1 mm where the studs are 0.4 mm: none may stand.
  const ChartRaster low = raster_of(plane(14, 14, 1.0), {-2, -2}, {16, 16}, 0.5, 0.1);
  auto refused = quilt_chart(prepared.value(), low, {}, {.window_area_mm2 = 400});
  ASSERT_TRUE(refused.ok()) << refused.error().message;
  EXPECT_TRUE(refused.value().elements.empty());
  EXPECT_GT(refused.value().report.refused_draft, 10u);
  // Two sheets 3 mm apart in depth meeting at x = 7: no element is placed across the step.
  std::vector<std::array<Vec3d, 3>> sheets = plane(7, 14, 1.0);
  for (auto t : plane(7, 14, 1.0)) {
    for (Vec3d& p : t) p = p + Vec3d{7, 0, 3};
    sheets.push_back(t);
  }
  const ChartRaster step = raster_of(sheets, {-2, -2}, {16, 16}, 0.5);
  auto placed = quilt_chart(prepared.value(), step, {}, {.window_area_mm2 = 400});
  ASSERT_TRUE(placed.ok());
  EXPECT_GT(placed.value().report.refused_uneven, 0u);
  for (const ChartElement& e : placed.value().elements) {
    EXPECT_TRUE(e.shape.bbox_max.x <= 7.25 || e.shape.bbox_min.x >= 6.75) << e.shape.centre.x;
    EXPECT_LT(e.depth_max_mm - e.depth_min_mm, 1.0);
  }
}

TEST(ChartQuilting, KeepsClearOfTheNeighboursElements) {
  const Swatch swatch = studs();
  auto prepared = PreparedSwatch::create(swatch);
  ASSERT_TRUE(prepared.ok());
  const ChartRaster raster = raster_of(plane(14, 14, 1.0), {-2, -2}, {16, 16}, 0.5);
  // Stud 0 of the swatch moved to the chart's middle, given as a neighbour's.
  ChartNeighbour n;
  const ElementShape s0 = measure_element(swatch.elements[0]);
  n.mesh = swatch.elements[0];
  const Vec2d to = Vec2d{7, 7} - s0.centre;
  for (Vec3f& p : n.mesh.positions) p = {static_cast<float>(p.x + to.x), static_cast<float>(p.y + to.y), p.z};
  n.footprint = measure_element(n.mesh).footprint;
  const std::vector<ChartNeighbour> neighbours{n};
  auto result = quilt_chart(prepared.value(), raster, neighbours, {.window_area_mm2 = 400});
  ASSERT_TRUE(result.ok());
  EXPECT_FALSE(result.value().elements.empty());
  for (const ChartElement& e : result.value().elements) {
    EXPECT_FALSE(convex_polygons_overlap(e.shape.footprint, n.footprint)) << e.shape.centre.x << " " << e.shape.centre.y;
  }
}

TEST(ChartQuilting, RefusesBadOptions) {
  auto prepared = PreparedSwatch::create(studs());
  ASSERT_TRUE(prepared.ok());
  const ChartRaster raster = raster_of(plane(4, 4, 1.0), {0, 0}, {4, 4}, 0.5);
  EXPECT_FALSE(quilt_chart(prepared.value(), raster, {}, {.window_area_mm2 = 0}).ok());
  EXPECT_FALSE(quilt_chart(prepared.value(), raster, {}, {.window_area_mm2 = 0.5}).ok());  // less than one cell
  EXPECT_FALSE(quilt_chart(prepared.value(), raster, {}, {.max_area_distortion = 0}).ok());
}

TEST(ElementHeightImage, HoldsTheTopAndFallsToZeroOffTheElement) {
  const Swatch swatch = studs();
  const SwatchElement& stud = swatch.elements[0];
  const ElementShape shape = measure_element(stud);
  auto image = element_height_image(stud, 0.02);
  ASSERT_TRUE(image.ok());
  EXPECT_NEAR(image.value().height_at(shape.centre), shape.height_mm, 1e-3);  // a flat top
  EXPECT_EQ(image.value().height_at(shape.bbox_max + Vec2d{0.1, 0.1}), 0.0);
  EXPECT_EQ(image.value().height_at({-100, -100}), 0.0);
  for (float h : image.value().heights) {
    EXPECT_GE(h, 0.0f);
    EXPECT_LE(h, shape.height_mm + 1e-6);
  }
  EXPECT_FALSE(element_height_image(stud, 0).ok());
}

TEST(DisplaceWithElement, IsTheGrainOffTheElementsAndBlendsOnThem) {
  DisplacementRule rule;
  rule.depth_mm = 0.1;
  rule.draft_deg_per_mm = std::nullopt;
  const Vec3f p{1, 2, 3}, up{0, 0, 1};
  const DisplacedVertex grain = displace_vertex(rule, p, up, 0.5);
  const DisplacedVertex off = displace_vertex_with_element(rule, p, up, 0.5, 0.0, ElementBlend::Union);
  EXPECT_EQ(off.position, grain.position);
  EXPECT_EQ(off.offset_mm, grain.offset_mm);
  EXPECT_FLOAT_EQ(displace_vertex_with_element(rule, p, up, 0.5, 0.3, ElementBlend::Union).offset_mm, 0.3f);
  EXPECT_FLOAT_EQ(displace_vertex_with_element(rule, p, up, 0.5, 0.01, ElementBlend::Union).offset_mm, 0.05f);
  EXPECT_FLOAT_EQ(displace_vertex_with_element(rule, p, up, 0.5, 0.3, ElementBlend::Add).offset_mm, 0.35f);
  rule.invert = true;  // the die: elements cut in
  EXPECT_FLOAT_EQ(displace_vertex_with_element(rule, p, up, 0.5, 0.3, ElementBlend::Union).offset_mm, -0.3f);
  // The draft rule limits the element on a wall: 30 deg of draft at 60 deg/mm allows 0.5 mm.
  rule.invert = false;
  rule.draft_deg_per_mm = 60;
  const Vec3f wall{static_cast<float>(std::cos(M_PI / 6)), 0, static_cast<float>(std::sin(M_PI / 6))};
  const DisplacedVertex limited = displace_vertex_with_element(rule, p, wall, 0.0, 0.8, ElementBlend::Union);
  EXPECT_NEAR(limited.offset_mm, 0.5, 1e-5);
  EXPECT_TRUE(limited.reduced);
  EXPECT_EQ(parse_element_blend("add").value(), ElementBlend::Add);
  EXPECT_FALSE(parse_element_blend("max").ok());
}

}  // namespace
}  // namespace grain
