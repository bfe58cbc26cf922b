#include "grain/core/mesh_analysis.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "grain/core/mesh_welder.hpp"
#include "support/named_meshes.hpp"

namespace grain {
namespace {

WeldedMesh weld(const std::vector<Triangle>& soup) {
  Result<MeshWelder> welder = MeshWelder::create();
  EXPECT_TRUE(welder.ok());
  EXPECT_TRUE(welder.value().add(soup).ok());
  return welder.value().release();
}

MeshStatistics analyze(const WeldedMesh& mesh, std::uint64_t budget = std::uint64_t{1} << 20) {
  Result<MeshStatistics> stats = analyze_mesh(mesh.positions, mesh.triangles, MeshAnalysisOptions{budget});
  EXPECT_TRUE(stats.ok()) << (stats.ok() ? "" : stats.error().message);
  return stats.ok() ? stats.value() : MeshStatistics{};
}

MeshStatistics analyze(const std::vector<Triangle>& soup) { return analyze(weld(soup)); }

// A wavy 60 x 40 grid with jittered vertices (a fixed LCG), so side lengths are all different.
std::vector<Triangle> jittered_grid() {
  std::uint32_t state = 12345;
  auto jitter = [&state] {
    state = state * 1664525u + 1013904223u;
    return float(state >> 8) / float(1u << 24) * 0.3f - 0.15f;
  };
  const int nx = 60, ny = 40;
  std::vector<Vec3f> p;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) p.push_back({float(i) + jitter(), float(j) + jitter(), std::sin(0.3f * float(i))});
  }
  std::vector<Triangle> soup;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
      soup.push_back(Triangle{{p[a], p[b], p[c]}});
      soup.push_back(Triangle{{p[a], p[c], p[d]}});
    }
  }
  return soup;
}

std::vector<Triangle> translated(std::vector<Triangle> soup, Vec3f offset) {
  for (Triangle& t : soup) {
    for (Vec3f& p : t.v) p = p + offset;
  }
  return soup;
}

TEST(MeshAnalysis, ClosedCubeIsOneClosedManifoldComponentWithEulerTwo) {
  const MeshStatistics s = analyze(test::unit_cube());
  EXPECT_EQ(s.triangle_count, 12u);
  EXPECT_EQ(s.vertex_count, 8u);
  EXPECT_EQ(s.edge_count, 18u);
  EXPECT_EQ(s.boundary_edge_count, 0u);
  EXPECT_EQ(s.non_manifold_edge_count, 0u);
  EXPECT_EQ(s.orientation_inconsistent_edge_count, 0u);
  EXPECT_EQ(s.boundary_loop_count, 0u);
  EXPECT_EQ(s.component_count, 1u);
  EXPECT_EQ(s.euler_characteristic(), 2);
  EXPECT_TRUE(s.is_closed_manifold());
}

TEST(MeshAnalysis, CubeHasUnitAreaFacesUnitBoxAndRightIsoscelesTriangles) {
  const MeshStatistics s = analyze(test::unit_cube());
  EXPECT_DOUBLE_EQ(s.total_area_mm2, 6.0);
  EXPECT_EQ(s.bbox_min, (Vec3f{0, 0, 0}));
  EXPECT_EQ(s.bbox_max, (Vec3f{1, 1, 1}));
  EXPECT_DOUBLE_EQ(s.edge_length_min_mm, 1.0);
  EXPECT_DOUBLE_EQ(s.edge_length_median_mm, 1.0);  // 24 sides of 1, 12 of sqrt(2)
  EXPECT_DOUBLE_EQ(s.edge_length_max_mm, std::sqrt(2.0));
  EXPECT_NEAR(s.smallest_angle_deg, 45.0, 1e-9);
  EXPECT_EQ(s.degenerate_triangle_count, 0u);
}

TEST(MeshAnalysis, TetrahedronIsClosedWithEulerTwo) {
  const MeshStatistics s = analyze(test::tetrahedron());
  EXPECT_TRUE(s.is_closed_manifold());
  EXPECT_EQ(s.edge_count, 6u);
  EXPECT_EQ(s.euler_characteristic(), 2);
}

TEST(MeshAnalysis, OpenSquareHasFourBoundaryEdgesInOneLoop) {
  const MeshStatistics s = analyze(test::open_square());
  EXPECT_EQ(s.boundary_edge_count, 4u);
  EXPECT_EQ(s.boundary_loop_count, 1u);
  EXPECT_EQ(s.non_manifold_edge_count, 0u);
  EXPECT_EQ(s.orientation_inconsistent_edge_count, 0u);
  EXPECT_EQ(s.euler_characteristic(), 1);
}

TEST(MeshAnalysis, OpenConeIsADiscWithOneBoundaryLoop) {
  const MeshStatistics s = analyze(test::open_cone(12));
  EXPECT_EQ(s.vertex_count, 13u);
  EXPECT_EQ(s.boundary_edge_count, 12u);
  EXPECT_EQ(s.boundary_loop_count, 1u);
  EXPECT_EQ(s.component_count, 1u);
  EXPECT_EQ(s.euler_characteristic(), 1);
  EXPECT_EQ(s.orientation_inconsistent_edge_count, 0u);
}

TEST(MeshAnalysis, CountsTheEdgeSharedByThreeTrianglesAsNonManifold) {
  const MeshStatistics s = analyze(test::non_manifold_edge());
  EXPECT_EQ(s.non_manifold_edge_count, 1u);
  EXPECT_EQ(s.boundary_edge_count, 6u);
  EXPECT_EQ(s.orientation_inconsistent_edge_count, 1u);
  EXPECT_FALSE(s.is_closed_manifold());
}

TEST(MeshAnalysis, CountsTwoDisjointTetrahedraAsTwoComponents) {
  const MeshStatistics s = analyze(test::two_disjoint_tetrahedra());
  EXPECT_EQ(s.component_count, 2u);
  EXPECT_TRUE(s.is_closed_manifold());
  EXPECT_EQ(s.euler_characteristic(), 4);
}

TEST(MeshAnalysis, CountsAZeroAreaTriangleAsDegenerateButKeepsItsEdges) {
  const MeshStatistics s = analyze(test::degenerate_triangle());
  EXPECT_EQ(s.degenerate_triangle_count, 1u);
  EXPECT_EQ(s.collapsed_triangle_count, 0u);
  EXPECT_NEAR(s.smallest_angle_deg, 45.0, 1e-9);  // the sliver is left out of the angles
  EXPECT_DOUBLE_EQ(s.total_area_mm2, 1.0);
  EXPECT_DOUBLE_EQ(s.edge_length_min_mm, 0.5);
}

TEST(MeshAnalysis, CountsATriangleWithARepeatedVertexAsCollapsed) {
  WeldedMesh mesh = weld(test::unit_cube());
  mesh.triangles.push_back({0, 0, 1});
  const MeshStatistics s = analyze(mesh);
  EXPECT_EQ(s.degenerate_triangle_count, 1u);
  EXPECT_EQ(s.collapsed_triangle_count, 1u);
  EXPECT_TRUE(s.is_closed_manifold());  // it has no proper edges
  EXPECT_EQ(s.euler_characteristic(), 2);
}

TEST(MeshAnalysis, FindsTheThreeEdgesOfAFlippedTriangle) {
  const MeshStatistics s = analyze(test::cube_with_flipped_triangle());
  EXPECT_EQ(s.orientation_inconsistent_edge_count, 3u);
  EXPECT_EQ(s.boundary_edge_count, 0u);
  EXPECT_EQ(s.non_manifold_edge_count, 0u);
}

TEST(MeshAnalysis, CountsUnreferencedVerticesApartFromComponents) {
  WeldedMesh mesh = weld(test::tetrahedron());
  mesh.positions.push_back({5, 5, 5});
  const MeshStatistics s = analyze(mesh);
  EXPECT_EQ(s.unreferenced_vertex_count, 1u);
  EXPECT_EQ(s.component_count, 1u);
  EXPECT_EQ(s.euler_characteristic(), 2);
  EXPECT_EQ(s.bbox_max, (Vec3f{5, 5, 5}));
}

TEST(MeshAnalysis, GivesTheSameStatisticsUnderATinyBudgetAsUnderALargeOne) {
  std::vector<Triangle> soup = jittered_grid();
  for (const Triangle& t : translated(test::non_manifold_edge(), {100, 0, 0})) soup.push_back(t);
  for (const Triangle& t : translated(test::cube_with_flipped_triangle(), {200, 0, 0})) soup.push_back(t);
  const WeldedMesh mesh = weld(soup);
  const MeshStatistics large = analyze(mesh, std::uint64_t{256} << 20);
  const MeshStatistics tiny = analyze(mesh, kMinAnalysisBudgetBytes);
  EXPECT_EQ(large.edge_pass_count, 1u);
  EXPECT_GT(tiny.edge_pass_count, 100u);
  EXPECT_EQ(tiny.edge_count, large.edge_count);
  EXPECT_EQ(tiny.boundary_edge_count, large.boundary_edge_count);
  EXPECT_EQ(tiny.non_manifold_edge_count, large.non_manifold_edge_count);
  EXPECT_EQ(tiny.orientation_inconsistent_edge_count, large.orientation_inconsistent_edge_count);
  EXPECT_EQ(tiny.boundary_loop_count, large.boundary_loop_count);
  EXPECT_EQ(tiny.component_count, large.component_count);
  EXPECT_EQ(tiny.edge_length_median_mm, large.edge_length_median_mm);
  // And the counts are right: grid (60 x 40 quads) + book + cube.
  EXPECT_EQ(large.component_count, 3u);
  EXPECT_EQ(large.boundary_edge_count, 2u * (60 + 40) + 6u);
  EXPECT_EQ(large.boundary_loop_count, 2u);  // the grid's rim; the book's border is one connected graph
  EXPECT_EQ(large.non_manifold_edge_count, 1u);
  EXPECT_EQ(large.orientation_inconsistent_edge_count, 1u + 3u);
  EXPECT_EQ(large.edge_count, (60u * 41 + 40u * 61 + 60u * 40) + 7u + 18u);
}

TEST(MeshAnalysis, GivesTheSameStatisticsOnOneThreadAsOnAll) {
  const WeldedMesh mesh = weld(jittered_grid());
  MeshStatistics one_thread;
  tbb::task_arena(1).execute([&] { one_thread = analyze(mesh, 4096); });
  const MeshStatistics all_threads = analyze(mesh, 4096);
  EXPECT_EQ(one_thread.edge_count, all_threads.edge_count);
  EXPECT_EQ(one_thread.boundary_edge_count, all_threads.boundary_edge_count);
  EXPECT_EQ(one_thread.orientation_inconsistent_edge_count, all_threads.orientation_inconsistent_edge_count);
  EXPECT_EQ(one_thread.edge_pass_count, all_threads.edge_pass_count);
  EXPECT_EQ(one_thread.edge_length_median_mm, all_threads.edge_length_median_mm);
  EXPECT_EQ(one_thread.total_area_mm2, all_threads.total_area_mm2);
}

TEST(MeshAnalysis, MedianMatchesABruteForceMedian) {
  const WeldedMesh mesh = weld(jittered_grid());
  std::vector<double> sides;
  for (const TriangleIds& t : mesh.triangles) {
    for (int c = 0; c < 3; ++c) {
      sides.push_back(norm(vec_cast<double>(mesh.positions[t[(c + 1) % 3]]) - vec_cast<double>(mesh.positions[t[c]])));
    }
  }
  std::sort(sides.begin(), sides.end());
  const double expected = sides[(sides.size() - 1) / 2];
  for (std::uint64_t budget : {kMinAnalysisBudgetBytes, std::uint64_t{4096}, std::uint64_t{1} << 24}) {
    const MeshStatistics s = analyze(mesh, budget);
    EXPECT_EQ(s.edge_length_median_mm, expected) << budget;
    EXPECT_EQ(s.edge_length_min_mm, sides.front());
    EXPECT_EQ(s.edge_length_max_mm, sides.back());
  }
}

TEST(MeshAnalysis, RefusesAnEdgeUsedByMoreTrianglesThanTheBufferHolds) {
  std::vector<Triangle> book;
  for (int k = 0; k < 20; ++k) {
    const float a = 0.3f * float(k);
    book.push_back(Triangle{{Vec3f{0, 0, 0}, Vec3f{1, 0, 0}, Vec3f{0, std::cos(a), std::sin(a)}}});
  }
  const WeldedMesh mesh = weld(book);
  Result<MeshStatistics> tiny = analyze_mesh(mesh.positions, mesh.triangles, MeshAnalysisOptions{64});
  ASSERT_FALSE(tiny.ok());
  EXPECT_EQ(tiny.error().code, ErrorCode::TooLarge);
  const MeshStatistics s = analyze(mesh);
  EXPECT_EQ(s.non_manifold_edge_count, 1u);
}

TEST(MeshAnalysis, RejectsAVertexIdOutOfRange) {
  WeldedMesh mesh = weld(test::tetrahedron());
  mesh.triangles.push_back({0, 1, 4});
  Result<MeshStatistics> s = analyze_mesh(mesh.positions, mesh.triangles);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(s.error().message.find("triangle 4"), std::string::npos) << s.error().message;
}

TEST(MeshAnalysis, RejectsABudgetBelowTheMinimum) {
  const WeldedMesh mesh = weld(test::tetrahedron());
  Result<MeshStatistics> s = analyze_mesh(mesh.positions, mesh.triangles, MeshAnalysisOptions{8});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::InvalidArgument);
}

TEST(MeshAnalysis, AnEmptyMeshHasZeroCounts) {
  const MeshStatistics s = analyze(WeldedMesh{});
  EXPECT_EQ(s.triangle_count, 0u);
  EXPECT_EQ(s.edge_count, 0u);
  EXPECT_EQ(s.component_count, 0u);
  EXPECT_EQ(s.edge_length_median_mm, 0.0);
  EXPECT_EQ(s.euler_characteristic(), 0);
}

}  // namespace
}  // namespace grain
