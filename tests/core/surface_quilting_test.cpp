// Mesh quilting over a curved surface (surface_quilting.hpp) on the paper's 1/8 sphere: patches within the
// distortion bound, elements closed and apart, 99 % of them keeping footprint area and height within 5 %.
#include "grain/core/surface_quilting.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "grain/core/demo_parts.hpp"
#include "grain/core/mesh_welder.hpp"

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

const SurfaceQuiltingResult& octant_result() {
  static const SurfaceQuiltingResult result = [] {
    const SurfaceMesh octant = demo_part(DemoShape::Octant, 1.0);
    auto swatch = make_swatch({.kind = SwatchKind::Domes, .pitch_mm = 2.0, .jitter = 0.25, .seed = 3});
    EXPECT_TRUE(swatch.ok());
    auto r = quilt_elements_on_surface(octant, swatch.value(), {.max_area_distortion = 0.05, .seed = 1, .is_cancelled = {}});
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    return r.ok() ? std::move(r.value()) : SurfaceQuiltingResult{};
  }();
  return result;
}

TEST(SurfaceQuilting, EveryPatchOfTheOctantIsWithinTheDistortionBound) {
  const SurfaceQuiltingReport& r = octant_result().report;
  EXPECT_GT(r.patches, 1u);
  EXPECT_LE(r.max_area_distortion, 0.05);
}

TEST(SurfaceQuilting, NinetyNinePercentOfElementsKeepFootprintAreaAndHeightWithinFivePercent) {
  const SurfaceQuiltingResult& r = octant_result();
  ASSERT_GT(r.elements.size(), 100u);  // the octant is 982 mm², the domes ~0.27 per mm²
  EXPECT_GE(r.report.footprint_within_5pct, 0.99);
  EXPECT_GE(r.report.height_within_5pct, 0.99);
}

TEST(SurfaceQuilting, ElementsAreClosedAndStandInTheShellOverTheSphere) {
  for (const SurfaceElement& e : octant_result().elements) {
    SwatchElement closed_check = e.mesh;
    EXPECT_TRUE(measure_element(closed_check).is_closed);
    double lowest = 1e9, highest = 0;
    for (Vec3f p : e.mesh.positions) {
      const double r = norm(vec_cast<double>(p));
      lowest = std::min(lowest, r);
      highest = std::max(highest, r);
    }
    EXPECT_GT(lowest, 25.0 - 0.02);  // the base lies on the faceted sphere (chords sag below R by < 0.01 mm)
    EXPECT_LT(highest, 25.0 + 0.6);
  }
}

TEST(SurfaceQuilting, GivesTheSameElementsAtAnyThreadCount) {
  const SurfaceMesh octant = demo_part(DemoShape::Octant, 2.0);
  auto swatch = make_swatch({.kind = SwatchKind::Studs, .pitch_mm = 3.0, .jitter = 0.25, .seed = 2});
  ASSERT_TRUE(swatch.ok());
  SurfaceQuiltingResult one, two;
  tbb::task_arena(1).execute([&] { one = quilt_elements_on_surface(octant, swatch.value(), {.seed = 4, .is_cancelled = {}}).value(); });
  tbb::task_arena(2).execute([&] { two = quilt_elements_on_surface(octant, swatch.value(), {.seed = 4, .is_cancelled = {}}).value(); });
  ASSERT_EQ(one.elements.size(), two.elements.size());
  for (std::size_t k = 0; k < one.elements.size(); ++k) {
    EXPECT_EQ(one.elements[k].mesh.positions, two.elements[k].mesh.positions) << k;
  }
}

}  // namespace
}  // namespace grain
