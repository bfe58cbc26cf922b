// The named test meshes, written out by hand so each one's invariants are easy to check by eye.
#include "support/named_meshes.hpp"

#include <cmath>
#include <numbers>
#include <utility>

namespace grain::test {
namespace {

Triangle tri(Vec3f a, Vec3f b, Vec3f c) { return Triangle{{a, b, c}}; }

std::vector<Triangle> tetrahedron_at(Vec3f o) {
  const Vec3f p0 = o, p1 = o + Vec3f{1, 0, 0}, p2 = o + Vec3f{0, 1, 0}, p3 = o + Vec3f{0, 0, 1};
  return {tri(p0, p2, p1), tri(p0, p1, p3), tri(p0, p3, p2), tri(p1, p2, p3)};
}

}  // namespace

std::vector<Triangle> unit_cube() {
  auto c = [](int i) { return Vec3f{float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1)}; };
  // Each face as a quad counter-clockwise seen from outside, corner i = (x, y, z) bits.
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  std::vector<Triangle> out;
  for (const auto& f : faces) {
    out.push_back(tri(c(f[0]), c(f[1]), c(f[2])));
    out.push_back(tri(c(f[0]), c(f[2]), c(f[3])));
  }
  return out;
}

std::vector<Triangle> tetrahedron() { return tetrahedron_at({0, 0, 0}); }

std::vector<Triangle> open_square() {
  return {tri({0, 0, 0}, {1, 0, 0}, {1, 1, 0}), tri({0, 0, 0}, {1, 1, 0}, {0, 1, 0})};
}

std::vector<Triangle> open_cone(int segments) {
  std::vector<Triangle> out;
  auto ring = [segments](int i) {
    const double a = 2.0 * std::numbers::pi * (i % segments) / segments;
    return Vec3f{float(std::cos(a)), float(std::sin(a)), 0.0f};
  };
  for (int i = 0; i < segments; ++i) out.push_back(tri({0, 0, 1}, ring(i), ring(i + 1)));
  return out;
}

std::vector<Triangle> non_manifold_edge() {
  return {tri({0, 0, 0}, {1, 0, 0}, {0, 1, 0}), tri({1, 0, 0}, {0, 0, 0}, {0, -1, 0}),
          tri({0, 0, 0}, {1, 0, 0}, {0, 0, 1})};
}

std::vector<Triangle> two_disjoint_tetrahedra() {
  std::vector<Triangle> out = tetrahedron_at({0, 0, 0});
  for (const Triangle& t : tetrahedron_at({10, 0, 0})) out.push_back(t);
  return out;
}

std::vector<Triangle> degenerate_triangle() {
  std::vector<Triangle> out = open_square();
  out.push_back(tri({0, 0, 0}, {0.5f, 0, 0}, {1, 0, 0}));
  return out;
}

std::vector<Triangle> cube_with_flipped_triangle() {
  std::vector<Triangle> out = unit_cube();
  std::swap(out[0].v[1], out[0].v[2]);
  return out;
}

}  // namespace grain::test
