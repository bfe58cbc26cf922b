// The curved-surface pieces of mesh quilting (conformal_map.hpp): the free-boundary conformal map keeps a flat
// patch's shape, bounds a spherical patch's area distortion by shrinking it, and embeds elements in the shell with
// their footprint area and height kept within the bound.
#include "grain/core/conformal_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace grain {
namespace {

// A cap of the sphere of radius r about +z, from the pole to polar angle theta_max: a pole vertex, rings x sectors.
SurfaceMesh sphere_cap(double r, double theta_max, int rings, int sectors) {
  SurfaceMesh m;
  m.positions.push_back({0, 0, r});
  for (int i = 1; i <= rings; ++i) {
    const double theta = theta_max * i / rings;
    for (int j = 0; j < sectors; ++j) {
      const double phi = 2 * std::numbers::pi * j / sectors;
      m.positions.push_back({r * std::sin(theta) * std::cos(phi), r * std::sin(theta) * std::sin(phi), r * std::cos(theta)});
    }
  }
  const auto id = [sectors](int ring, int j) { return static_cast<std::uint32_t>(1 + (ring - 1) * sectors + (j % sectors)); };
  for (int j = 0; j < sectors; ++j) m.triangles.push_back({0, id(1, j), id(1, j + 1)});
  for (int i = 1; i < rings; ++i) {
    for (int j = 0; j < sectors; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

SurfaceMesh flat_grid(int n, double step) {
  SurfaceMesh m;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) m.positions.push_back({i * step, j * step * 0.9 + 0.1 * i * step, 0});
  }
  const auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

TEST(ConformalMap, KeepsAFlatPatchsShape) {
  const SurfaceMesh m = flat_grid(8, 0.5);
  auto map = conformal_map(m);
  ASSERT_TRUE(map.ok()) << map.error().message;
  EXPECT_LT(map.value().max_area_distortion, 1e-9);
  EXPECT_EQ(map.value().flipped_triangles, 0u);
  for (const TriangleIds& t : m.triangles) {
    for (int k = 0; k < 3; ++k) {
      const Vec3d d3 = m.positions[t[k]] - m.positions[t[(k + 1) % 3]];
      const Vec2d d2 = map.value().uv[t[k]] - map.value().uv[t[(k + 1) % 3]];
      EXPECT_NEAR(std::hypot(d2.x, d2.y), norm(d3), 1e-9);
    }
  }
}

TEST(ConformalMap, RefusesAClosedSurfaceAndAnEmptyOne) {
  SurfaceMesh tetra{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}}};
  EXPECT_EQ(conformal_map(tetra).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(conformal_map(SurfaceMesh{}).error().code, ErrorCode::InvalidArgument);
}

TEST(GrowPatch, ShrinksASphericalPatchUntilItsAreaDistortionIsWithinTheBound) {
  const SurfaceMesh sphere = sphere_cap(25, 1.2, 40, 96);
  const auto neighbours = triangle_neighbours(sphere);
  const PatchOptions options{.max_area_mm2 = 1500, .max_area_distortion = 0.05};
  auto patch = grow_patch(sphere, neighbours, 0, {}, options);
  ASSERT_TRUE(patch.ok()) << patch.error().message;
  EXPECT_GT(patch.value().shrink_steps, 0u);  // 1500 mm² of a 25 mm sphere is too curved for 5 %
  EXPECT_LE(patch.value().map.max_area_distortion, 0.05);
  EXPECT_EQ(patch.value().map.flipped_triangles, 0u);
  EXPECT_GT(patch.value().area_mm2, 100);
  EXPECT_LE(patch.value().area_mm2, 1500);
}

TEST(GrowPatch, SkipsTakenTrianglesAndRefusesATakenSeed) {
  const SurfaceMesh sphere = sphere_cap(25, 0.5, 10, 32);
  const auto neighbours = triangle_neighbours(sphere);
  std::vector<std::uint8_t> taken(sphere.triangles.size(), 0);
  for (std::size_t f = 0; f < 32; ++f) taken[f] = 1;  // the fan around the pole
  auto patch = grow_patch(sphere, neighbours, 40, taken, {.max_area_mm2 = 1e6, .max_area_distortion = 1.0});
  ASSERT_TRUE(patch.ok());
  for (std::uint32_t f : patch.value().triangles) EXPECT_FALSE(taken[f]) << f;
  EXPECT_FALSE(grow_patch(sphere, neighbours, 0, taken, {}).ok());
}

TEST(PatchEmbedding, PutsAnElementInTheShellWithItsFootprintAreaAndHeightWithinTheBound) {
  const double r = 25;
  const SurfaceMesh sphere = sphere_cap(r, 0.6, 40, 128);
  const auto neighbours = triangle_neighbours(sphere);
  auto patch = grow_patch(sphere, neighbours, 0, {}, {.max_area_mm2 = 300, .max_area_distortion = 0.05});
  ASSERT_TRUE(patch.ok());
  std::vector<Vec3d> normals;
  for (Vec3d p : patch.value().mesh.positions) normals.push_back(normalized(p));
  const PatchEmbedding embedding(patch.value(), normals);

  // A vertex's own parameter point lands on it.
  const Vec2d uv0 = patch.value().map.uv[3];
  const auto on = embedding.embed(uv0, 0.0);
  ASSERT_TRUE(on.has_value());
  EXPECT_LT(norm(*on - patch.value().mesh.positions[3]), 1e-9);

  // A dome of the swatch generator, centred on the patch's parameter centroid.
  auto swatch = make_swatch({.kind = SwatchKind::Domes, .pitch_mm = 2.0, .jitter = 0.0, .seed = 1});
  ASSERT_TRUE(swatch.ok());
  const SwatchElement& dome = swatch.value().elements[swatch.value().elements.size() / 2];
  const ElementShape shape = measure_element(dome);
  Vec2d centroid{};
  for (Vec2d p : patch.value().map.uv) centroid = centroid + p * (1.0 / static_cast<double>(patch.value().map.uv.size()));
  std::vector<Vec3d> embedded;
  double max_height = 0;
  for (Vec3f v : dome.positions) {
    const Vec2d p = Vec2d{v.x, v.y} - shape.centre + centroid;
    const auto x = embedding.embed(p, v.z);
    ASSERT_TRUE(x.has_value());
    embedded.push_back(*x);
    max_height = std::max(max_height, norm(*x) - r);
  }
  double bottom_area = 0;
  for (const TriangleIds& t : dome.triangles) {
    const Vec3f a = dome.positions[t[0]], b = dome.positions[t[1]], c = dome.positions[t[2]];
    if (a.z != 0 || b.z != 0 || c.z != 0) continue;
    bottom_area += 0.5 * norm(cross(embedded[t[1]] - embedded[t[0]], embedded[t[2]] - embedded[t[0]]));
  }
  EXPECT_NEAR(bottom_area / shape.base_area_mm2, 1.0, 0.05);
  EXPECT_NEAR(max_height / shape.height_mm, 1.0, 0.05);
}

}  // namespace
}  // namespace grain
