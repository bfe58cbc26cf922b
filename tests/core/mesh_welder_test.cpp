#include "grain/core/mesh_welder.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "support/named_meshes.hpp"

namespace grain {
namespace {

MeshWelder make_welder(const MeshWelderOptions& options = {}) {
  Result<MeshWelder> welder = MeshWelder::create(options);
  EXPECT_TRUE(welder.ok());
  return std::move(welder).value();
}

TEST(MeshWelder, WeldsCubeSoupIntoEightVertices) {
  MeshWelder welder = make_welder();
  ASSERT_TRUE(welder.add(test::unit_cube()).ok());
  EXPECT_EQ(welder.triangle_count(), 12u);
  EXPECT_EQ(welder.vertex_count(), 8u);
  EXPECT_EQ(welder.merged_corner_count(), 36u - 8u);
}

TEST(MeshWelder, AssignsIdsInFirstSeenOrderAndKeepsTriangleOrder) {
  MeshWelder welder = make_welder();
  const std::vector<Triangle> cube = test::unit_cube();
  ASSERT_TRUE(welder.add(cube).ok());
  EXPECT_EQ(welder.triangles()[0], (TriangleIds{0, 1, 2}));
  for (std::size_t t = 0; t < cube.size(); ++t) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(welder.positions()[welder.triangles()[t][c]], cube[t].v[c]);
  }
}

TEST(MeshWelder, GivesTheSameIdsForAnyChunking) {
  const std::vector<Triangle> soup = test::two_disjoint_tetrahedra();
  MeshWelder whole = make_welder(), one_by_one = make_welder();
  ASSERT_TRUE(whole.add(soup).ok());
  for (const Triangle& t : soup) ASSERT_TRUE(one_by_one.add(std::span<const Triangle>(&t, 1)).ok());
  ASSERT_EQ(whole.vertex_count(), one_by_one.vertex_count());
  EXPECT_TRUE(std::equal(whole.triangles().begin(), whole.triangles().end(), one_by_one.triangles().begin()));
  EXPECT_TRUE(std::equal(whole.positions().begin(), whole.positions().end(), one_by_one.positions().begin()));
}

TEST(MeshWelder, TreatsNegativeZeroAsZero) {
  MeshWelder welder = make_welder();
  const Triangle a{{Vec3f{0, 0, 0}, Vec3f{1, 0, 0}, Vec3f{0, 1, 0}}};
  const Triangle b{{Vec3f{-0.0f, 0, -0.0f}, Vec3f{0, -1, 0}, Vec3f{1, 0, 0}}};
  ASSERT_TRUE(welder.add(std::vector<Triangle>{a, b}).ok());
  EXPECT_EQ(welder.vertex_count(), 4u);
  EXPECT_EQ(welder.triangles()[1][0], 0u);
}

TEST(MeshWelder, KeepsCornersOneUlpApartSeparateWhenExact) {
  std::vector<Triangle> cube = test::unit_cube();
  cube[0].v[0].x = std::nextafter(cube[0].v[0].x, 1.0f);
  MeshWelder welder = make_welder();
  ASSERT_TRUE(welder.add(cube).ok());
  EXPECT_EQ(welder.vertex_count(), 9u);
}

TEST(MeshWelder, ToleranceMergesJitteredCornersAndKeepsTheFirstPosition) {
  std::vector<Triangle> cube = test::unit_cube();
  // Jitter every corner by a few micrometres, differently per corner occurrence.
  int k = 0;
  for (Triangle& t : cube) {
    for (Vec3f& p : t.v) {
      p = p + Vec3f{1e-4f * float(k % 3), -1e-4f * float(k % 2), k % 5 == 0 ? 2e-4f : 0.0f};
      ++k;
    }
  }
  MeshWelder exact = make_welder();
  ASSERT_TRUE(exact.add(cube).ok());
  EXPECT_GT(exact.vertex_count(), 8u);

  MeshWelder snapped = make_welder(MeshWelderOptions{.tolerance_mm = 0.01});
  ASSERT_TRUE(snapped.add(cube).ok());
  EXPECT_EQ(snapped.vertex_count(), 8u);
  EXPECT_EQ(snapped.positions()[0], cube[0].v[0]);  // the first corner seen, not a lattice point
}

TEST(MeshWelder, ToleranceSnapsToALatticeRatherThanTestingDistances) {
  // With a 1 mm lattice: 0.49 and 0.51 round to 0 and 1 (kept apart although 0.02 mm close); 0.55 and 1.45 both
  // round to 1 (merged although 0.9 mm apart).
  auto at_x = [](float x) { return Triangle{{Vec3f{x, 0, 0}, Vec3f{x, 5, 0}, Vec3f{x, 0, 5}}}; };
  MeshWelder close = make_welder(MeshWelderOptions{.tolerance_mm = 1.0});
  ASSERT_TRUE(close.add(std::vector<Triangle>{at_x(0.49f), at_x(0.51f)}).ok());
  EXPECT_EQ(close.vertex_count(), 6u);
  MeshWelder far = make_welder(MeshWelderOptions{.tolerance_mm = 1.0});
  ASSERT_TRUE(far.add(std::vector<Triangle>{at_x(0.55f), at_x(1.45f)}).ok());
  EXPECT_EQ(far.vertex_count(), 3u);
}

TEST(MeshWelder, RefusesMoreVerticesThanItsLimitAndStaysFailed) {
  MeshWelder welder = make_welder(MeshWelderOptions{.max_vertex_count = 5});
  const Status status = welder.add(test::unit_cube());
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code, ErrorCode::TooLarge);
  EXPECT_LE(welder.vertex_count(), 5u);
  const Status again = welder.add(test::tetrahedron());
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.error().code, ErrorCode::TooLarge);
}

TEST(MeshWelder, RejectsToleranceOutOfRange) {
  for (double t : {-1.0, 1e-12, 1e4, std::nan("")}) {
    Result<MeshWelder> welder = MeshWelder::create(MeshWelderOptions{.tolerance_mm = t});
    ASSERT_FALSE(welder.ok()) << t;
    EXPECT_EQ(welder.error().code, ErrorCode::InvalidArgument);
  }
}

TEST(MeshWelder, WeldsAGridLargerThanItsInitialTable) {
  // A 200 x 200 grid of quads as a soup: (201)^2 vertices, far beyond the initial 1024 slots.
  std::vector<Triangle> soup;
  const int n = 200;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const Vec3f a{float(i), float(j), 0}, b{float(i + 1), float(j), 0}, c{float(i + 1), float(j + 1), 0},
          d{float(i), float(j + 1), 0};
      soup.push_back(Triangle{{a, b, c}});
      soup.push_back(Triangle{{a, c, d}});
    }
  }
  MeshWelder welder = make_welder();
  ASSERT_TRUE(welder.reserve(soup.size()).ok());
  ASSERT_TRUE(welder.add(soup).ok());
  EXPECT_EQ(welder.vertex_count(), std::uint32_t((n + 1) * (n + 1)));
  for (std::size_t t = 0; t < soup.size(); ++t) {
    for (int c = 0; c < 3; ++c) ASSERT_EQ(welder.positions()[welder.triangles()[t][c]], soup[t].v[c]);
  }
  EXPECT_GE(welder.memory_bytes(), welder.vertex_count() * 12u + welder.triangle_count() * 12u);
}

TEST(MeshWelder, ReleaseMovesTheMeshOutAndLeavesAnEmptyWelder) {
  MeshWelder welder = make_welder();
  ASSERT_TRUE(welder.add(test::unit_cube()).ok());
  const WeldedMesh mesh = welder.release();
  EXPECT_EQ(mesh.positions.size(), 8u);
  EXPECT_EQ(mesh.triangles.size(), 12u);
  EXPECT_EQ(welder.vertex_count(), 0u);
  ASSERT_TRUE(welder.add(test::tetrahedron()).ok());
  EXPECT_EQ(welder.vertex_count(), 4u);
}

}  // namespace
}  // namespace grain
