// Mesh quilting over a curved surface (surface_quilting.hpp) on the paper's 1/8 sphere: patches within the
// distortion bound, elements closed and apart, 99 % of them keeping footprint area and height within 5 %.
#include "grain/core/surface_quilting.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "grain/core/demo_parts.hpp"
#include "grain/core/mesh_welder.hpp"
#include "support/sanitizers.hpp"

namespace grain {
namespace {

SurfaceMesh demo_part(DemoShape shape, double edge_mm) {
  auto generator = DemoPartGenerator::create({.shape = shape, .edge_length_mm = edge_mm});
  EXPECT_TRUE(generator.ok());
  auto welder = MeshWelder::create();
  EXPECT_TRUE(welder.ok());
  std::vector<Triangle> chunk(1 << 14);
  while (const std::size_t n = generator.value().generate(chunk)) {
    EXPECT_TRUE(welder.value().add(std::span(chunk).first(n)).ok());
  }
  const WeldedMesh welded = welder.value().release();
  SurfaceMesh mesh;
  for (Vec3f p : welded.positions) mesh.positions.push_back(vec_cast<double>(p));
  mesh.triangles = welded.triangles;
  return mesh;
}

// The octant of the paper at 1 mm edges with domes at pitch 2 mm: the criteria of the curved synthesis. A few
// seconds in Release; the sanitizer suite runs the same code through the smaller cases below and the tool's test.
TEST(SurfaceQuilting, TheOctantsPatchesAndElementsKeepTheBounds) {
  if (test::kUnderAddressSanitizer) GTEST_SKIP() << "a large case; the Release suite runs it";
  const SurfaceMesh octant = demo_part(DemoShape::Octant, 1.0);
  auto swatch = make_swatch({.kind = SwatchKind::Domes, .pitch_mm = 2.0, .jitter = 0.25, .seed = 3});
  ASSERT_TRUE(swatch.ok());
  auto result = quilt_elements_on_surface(octant, swatch.value(), {.max_area_distortion = 0.05, .seed = 1});
  ASSERT_TRUE(result.ok()) << result.error().message;
  const SurfaceQuiltingResult& r = result.value();
  EXPECT_GT(r.report.patches, 1u);
  EXPECT_LE(r.report.max_area_distortion, 0.05);
  ASSERT_GT(r.elements.size(), 150u);  // the octant is 982 mm², the domes ~0.27 per mm² less a band at its rim
  EXPECT_GE(r.report.footprint_within_5pct, 0.99);
  EXPECT_GE(r.report.height_within_5pct, 0.99);
  for (const SurfaceElement& e : r.elements) {
    EXPECT_TRUE(measure_element(e.mesh).is_closed);
    double lowest = 1e9, highest = 0;
    for (Vec3f p : e.mesh.positions) {
      lowest = std::min(lowest, norm(vec_cast<double>(p)));
      highest = std::max(highest, norm(vec_cast<double>(p)));
    }
    EXPECT_GT(lowest, 25.0 - 0.02);  // the base lies on the faceted sphere (chords sag below R by < 0.01 mm)
    EXPECT_LT(highest, 25.0 + 0.6);
  }
}

TEST(SurfaceQuilting, GivesTheSameElementsAtAnyThreadCount) {
  if (test::kUnderAddressSanitizer) GTEST_SKIP() << "two whole syntheses; the Release suite runs it";
  const SurfaceMesh octant = demo_part(DemoShape::Octant, 3.0);
  auto swatch = make_swatch({.kind = SwatchKind::Studs, .pitch_mm = 3.0, .jitter = 0.25, .seed = 2});
  ASSERT_TRUE(swatch.ok());
  SurfaceQuiltingResult one, two;
  const SurfaceQuiltingOptions options{.seed = 4};
  tbb::task_arena(1).execute([&] { one = quilt_elements_on_surface(octant, swatch.value(), options).value(); });
  tbb::task_arena(2).execute([&] { two = quilt_elements_on_surface(octant, swatch.value(), options).value(); });
  ASSERT_GT(one.elements.size(), 10u);
  ASSERT_EQ(one.elements.size(), two.elements.size());
  for (std::size_t k = 0; k < one.elements.size(); ++k) {
    EXPECT_EQ(one.elements[k].mesh.positions, two.elements[k].mesh.positions) << k;
  }
}

TEST(SurfaceQuilting, RefusesBadOptions) {
  const SurfaceMesh octant = demo_part(DemoShape::Octant, 5.0);
  auto swatch = make_swatch({.kind = SwatchKind::Studs, .pitch_mm = 3.0});
  ASSERT_TRUE(swatch.ok());
  EXPECT_EQ(quilt_elements_on_surface(octant, swatch.value(), {.max_area_distortion = 0}).error().code,
            ErrorCode::InvalidArgument);
  EXPECT_EQ(quilt_elements_on_surface(octant, swatch.value(), {.crease_angle_deg = 0}).error().code,
            ErrorCode::InvalidArgument);
  EXPECT_EQ(quilt_elements_on_surface(SurfaceMesh{}, swatch.value(), {}).error().code, ErrorCode::InvalidArgument);
}

}  // namespace
}  // namespace grain
