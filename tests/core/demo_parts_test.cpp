#include "grain/core/demo_parts.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <utility>
#include <vector>

#include "grain/core/mesh_analysis.hpp"
#include "grain/core/mesh_welder.hpp"

namespace grain {
namespace {

std::vector<Triangle> generate(DemoShape shape, double edge_mm, std::size_t chunk = 4096) {
  Result<DemoPartGenerator> generator = DemoPartGenerator::create({shape, edge_mm});
  EXPECT_TRUE(generator.ok());
  if (!generator.ok()) return {};
  std::vector<Triangle> all, buffer(chunk);
  while (const std::size_t n = generator.value().generate(buffer)) all.insert(all.end(), buffer.begin(), buffer.begin() + n);
  EXPECT_EQ(all.size(), generator.value().triangle_count());
  EXPECT_EQ(generator.value().generated_count(), all.size());
  return all;
}

struct Part {
  std::vector<Triangle> soup;
  WeldedMesh mesh;
  MeshStatistics stats;
};

Part make_part(DemoShape shape, double edge_mm) {
  Part part;
  part.soup = generate(shape, edge_mm);
  Result<MeshWelder> welder = MeshWelder::create();
  EXPECT_TRUE(welder.ok() && welder.value().add(part.soup).ok());
  part.mesh = welder.value().release();
  Result<MeshStatistics> stats = analyze_mesh(part.mesh.positions, part.mesh.triangles);
  EXPECT_TRUE(stats.ok());
  if (stats.ok()) part.stats = stats.value();
  return part;
}

// Checks the boundary edges form exactly one simple cycle and returns its vertices.
std::set<std::uint32_t> single_boundary_cycle(const WeldedMesh& mesh) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
  for (const TriangleIds& t : mesh.triangles) {
    for (int c = 0; c < 3; ++c) ++uses[std::minmax(t[c], t[(c + 1) % 3])];
  }
  std::map<std::uint32_t, std::vector<std::uint32_t>> next;
  std::size_t boundary_edges = 0;
  for (const auto& [edge, count] : uses) {
    if (count != 1) continue;
    ++boundary_edges;
    next[edge.first].push_back(edge.second);
    next[edge.second].push_back(edge.first);
  }
  for (const auto& [v, around] : next) EXPECT_EQ(around.size(), 2u) << "boundary vertex " << v;
  if (next.empty()) return {};
  // Walk the cycle from one vertex; it must come back after visiting every boundary edge.
  std::set<std::uint32_t> visited;
  std::uint32_t previous = next.begin()->first, current = next.begin()->second[0];
  visited.insert(previous);
  std::size_t steps = 1;
  while (current != next.begin()->first && steps <= boundary_edges) {
    visited.insert(current);
    const std::vector<std::uint32_t>& around = next[current];
    const std::uint32_t step_to = around[0] == previous ? around[1] : around[0];
    previous = current;
    current = step_to;
    ++steps;
  }
  EXPECT_EQ(steps, boundary_edges);
  EXPECT_EQ(visited.size(), next.size());
  return visited;
}

double equilateral_count(double area_mm2, double edge_mm) { return 4.0 * area_mm2 / (std::sqrt(3.0) * edge_mm * edge_mm); }

void expect_good_triangles(const Part& part, double edge_mm) {
  const MeshStatistics& s = part.stats;
  EXPECT_EQ(s.degenerate_triangle_count, 0u);
  EXPECT_EQ(s.non_manifold_edge_count, 0u);
  EXPECT_EQ(s.orientation_inconsistent_edge_count, 0u);
  EXPECT_EQ(s.component_count, 1u);
  EXPECT_LE(s.edge_length_max_mm, 1.5 * edge_mm);
  EXPECT_GE(s.edge_length_min_mm, 0.3 * edge_mm);
  EXPECT_NEAR(s.edge_length_median_mm, edge_mm, 0.25 * edge_mm);
  EXPECT_GE(s.smallest_angle_deg, 30.0);
  const double expected = equilateral_count(s.total_area_mm2, edge_mm);
  EXPECT_NEAR(double(s.triangle_count), expected, 0.15 * expected);
}

TEST(DemoParts, ParsesShapeNamesAndRejectsOthers) {
  for (DemoShape shape : {DemoShape::Octant, DemoShape::Panel, DemoShape::Box}) {
    Result<DemoShape> parsed = parse_demo_shape(demo_shape_name(shape));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(parsed.value(), shape);
  }
  Result<DemoShape> bad = parse_demo_shape("sphere");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::InvalidArgument);
}

TEST(DemoParts, RejectsEdgeLengthsOutsideTheRange) {
  for (double edge : {0.0, -1.0, 1e-4, 11.0, std::nan(""), double(INFINITY)}) {
    Result<DemoPartGenerator> g = DemoPartGenerator::create({DemoShape::Box, edge});
    ASSERT_FALSE(g.ok()) << edge;
    EXPECT_EQ(g.error().code, ErrorCode::InvalidArgument);
  }
}

TEST(DemoParts, RefusesMoreTrianglesThanBinaryStlCounts) {
  Result<DemoPartGenerator> g = DemoPartGenerator::create({DemoShape::Panel, kMinDemoEdgeLengthMm});
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.error().code, ErrorCode::TooLarge);
}

TEST(DemoParts, KnowsTheTriangleCountOfAFinePanelUpFront) {
  Result<DemoPartGenerator> g = DemoPartGenerator::create({DemoShape::Panel, 0.05});
  ASSERT_TRUE(g.ok());
  EXPECT_GT(g.value().triangle_count(), 15'000'000u);
  EXPECT_LT(g.value().triangle_count(), 30'000'000u);
}

TEST(DemoParts, GivesTheSameTrianglesForAnyChunkSize) {
  for (DemoShape shape : {DemoShape::Octant, DemoShape::Panel, DemoShape::Box}) {
    const std::vector<Triangle> big = generate(shape, 4.0, 4096);
    EXPECT_EQ(generate(shape, 4.0, 1), big) << demo_shape_name(shape);
    EXPECT_EQ(generate(shape, 4.0, 7), big) << demo_shape_name(shape);
  }
}

TEST(DemoParts, BoxIsAClosedManifoldSphereWithOutwardNormals) {
  for (double edge : {2.0, 0.5}) {
    const Part box = make_part(DemoShape::Box, edge);
    EXPECT_EQ(box.stats.boundary_edge_count, 0u) << edge;
    EXPECT_EQ(box.stats.euler_characteristic(), 2) << edge;
    EXPECT_TRUE(box.stats.is_closed_manifold()) << edge;
    expect_good_triangles(box, edge);
    for (const Triangle& t : box.soup) {
      const Vec3d centroid = vec_cast<double>(t.v[0] + t.v[1] + t.v[2]) / 3.0;
      ASSERT_GT(dot(triangle_normal(t), centroid), 0.0);
    }
    EXPECT_EQ(box.stats.bbox_min, (Vec3f{-30, -20, -15}));
    EXPECT_EQ(box.stats.bbox_max, (Vec3f{30, 20, 15}));
    // Every vertex lies 5 mm (the edge radius) from the inner box [-25,25] x [-15,15] x [-10,10].
    const Vec3d inner{25, 15, 10};
    for (const Vec3f& p : box.mesh.positions) {
      const Vec3d q = vec_cast<double>(p);
      const Vec3d c{std::clamp(q.x, -inner.x, inner.x), std::clamp(q.y, -inner.y, inner.y),
                    std::clamp(q.z, -inner.z, inner.z)};
      ASSERT_NEAR(norm(q - c), 5.0, 1e-5);
    }
    // Flat faces 2(50x30 + 50x20 + 30x20), quarter cylinders 2 pi r (2 x 50), the corner sphere 4 pi r^2.
    const double area = 6200.0 + 2.0 * std::numbers::pi * 5.0 * 100.0 + 4.0 * std::numbers::pi * 25.0;
    EXPECT_NEAR(box.stats.total_area_mm2, area, 0.01 * area);
  }
}

TEST(DemoParts, OctantIsADiscOnTheSphereWithOneBoundaryLoop) {
  for (double edge : {1.0, 0.5}) {
    const Part octant = make_part(DemoShape::Octant, edge);
    EXPECT_EQ(octant.stats.boundary_loop_count, 1u);
    EXPECT_EQ(octant.stats.euler_characteristic(), 1);
    expect_good_triangles(octant, edge);
    const std::set<std::uint32_t> rim = single_boundary_cycle(octant.mesh);
    for (std::uint32_t v : rim) {
      const Vec3f p = octant.mesh.positions[v];
      EXPECT_TRUE(p.x == 0.0f || p.y == 0.0f || p.z == 0.0f) << v;
    }
    for (const Vec3f& p : octant.mesh.positions) {
      ASSERT_NEAR(norm(vec_cast<double>(p)), 25.0, 5e-6);
      ASSERT_TRUE(p.x >= 0 && p.y >= 0 && p.z >= 0);
    }
    for (const Triangle& t : octant.soup) {
      ASSERT_GT(dot(triangle_normal(t), vec_cast<double>(t.v[0])), 0.0);
    }
    const double area = std::numbers::pi * 25.0 * 25.0 / 2.0;
    EXPECT_NEAR(octant.stats.total_area_mm2, area, 0.01 * area);
  }
}

TEST(DemoParts, PanelIsOneUpwardSurfaceOpenOnlyAtItsBottomRim) {
  for (double edge : {2.0, 0.5}) {
    const Part panel = make_part(DemoShape::Panel, edge);
    EXPECT_EQ(panel.stats.boundary_loop_count, 1u);
    EXPECT_EQ(panel.stats.euler_characteristic(), 1);
    expect_good_triangles(panel, edge);
    const std::set<std::uint32_t> rim = single_boundary_cycle(panel.mesh);
    EXPECT_EQ(panel.stats.bbox_min.z, 0.0f);
    for (std::uint32_t v : rim) EXPECT_EQ(panel.mesh.positions[v].z, 0.0f);
    std::size_t on_rim_plane = 0;
    for (const Vec3f& p : panel.mesh.positions) on_rim_plane += p.z == 0.0f;
    EXPECT_EQ(on_rim_plane, rim.size());
    // A height field over the plan: every triangle faces up.
    for (const Triangle& t : panel.soup) ASSERT_GT(triangle_normal(t).z, 0.0);
    // About 150 x 100 x 28 mm.
    EXPECT_NEAR(panel.stats.bbox_max.x - panel.stats.bbox_min.x, 150.0, 5.0);
    EXPECT_NEAR(panel.stats.bbox_max.y - panel.stats.bbox_min.y, 100.0, 5.0);
    EXPECT_NEAR(panel.stats.bbox_max.z, 28.0, 0.01);
  }
}

TEST(DemoParts, PanelWallsHaveTheirDesignedDraftAngles) {
  const Part panel = make_part(DemoShape::Panel, 1.0);
  // Straight wall faces well below the fillets, by the side their normal faces: -y, +x, +y, -x.
  const double draft_deg[4] = {3.0, 5.0, 7.0, 10.0};
  const Vec3d outward[4] = {{0, -1, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}};
  int faces_checked[4] = {0, 0, 0, 0};
  for (const Triangle& t : panel.soup) {
    const Vec3d c = vec_cast<double>(t.v[0] + t.v[1] + t.v[2]) / 3.0;
    if (c.z > 12.0) continue;
    const Vec3d n = triangle_normal(t);
    for (int side = 0; side < 4; ++side) {
      if (dot(n, outward[side]) < 0.9) continue;
      if ((side % 2 == 0 && std::abs(c.x) > 60.0) || (side % 2 == 1 && std::abs(c.y) > 35.0)) continue;
      const double draft = std::asin(n.z) * 180.0 / std::numbers::pi;
      ASSERT_NEAR(draft, draft_deg[side], 0.05) << "side " << side;
      ++faces_checked[side];
    }
  }
  for (int side = 0; side < 4; ++side) EXPECT_GT(faces_checked[side], 500) << side;
}

}  // namespace
}  // namespace grain
