// The smallest enclosing cone: known answers, order independence, optimality against a brute-force search, and the
// hull reduction keeping the cone unchanged.
#include "grain/core/direction_cone.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>
#include <random>
#include <tuple>

#include "grain/core/normal_bins.hpp"

namespace grain {
namespace {

constexpr double kPi = std::numbers::pi;

Vec3d dir(double theta_deg, double phi_deg) {
  const double t = theta_deg * kPi / 180, p = phi_deg * kPi / 180;
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}

// Directions scattered in a cap of `radius_deg` around `axis_dir` (not uniformly: enough for the tests).
std::vector<Vec3d> scattered(std::size_t n, double radius_deg, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> t(0, radius_deg), p(0, 360);
  std::vector<Vec3d> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(dir(t(rng), p(rng)));
  return out;
}

double largest_angle(const Vec3d& axis, const std::vector<Vec3d>& points) {
  double worst = 0;
  for (const Vec3d& p : points) worst = std::max(worst, angle_between(axis, p));
  return worst;
}

TEST(DirectionCone, KnownAnswers) {
  const std::vector<Vec3d> one{dir(10, 20)};
  auto c1 = smallest_enclosing_cone(one);
  ASSERT_TRUE(c1);
  EXPECT_NEAR(c1->half_angle_rad, 0, 1e-15);
  // Two directions 40° apart: axis halfway, half-angle 20°.
  const std::vector<Vec3d> two{dir(20, 0), dir(20, 180)};
  auto c2 = smallest_enclosing_cone(two);
  ASSERT_TRUE(c2);
  EXPECT_NEAR(c2->half_angle_rad, 20 * kPi / 180, 1e-12);
  EXPECT_NEAR(c2->axis.z, 1, 1e-12);
  // A ring at 15° around the pole plus points inside it: the pole, 15°.
  std::vector<Vec3d> ring;
  for (int k = 0; k < 12; ++k) ring.push_back(dir(15, 30.0 * k));
  for (int k = 0; k < 5; ++k) ring.push_back(dir(5, 70.0 * k));
  auto c3 = smallest_enclosing_cone(ring);
  ASSERT_TRUE(c3);
  EXPECT_NEAR(c3->half_angle_rad, 15 * kPi / 180, 1e-12);
  EXPECT_NEAR(c3->axis.z, 1, 1e-12);
  // Nothing, only zero vectors, or directions spanning more than a hemisphere: no cone.
  EXPECT_FALSE(smallest_enclosing_cone(std::vector<Vec3d>{}));
  EXPECT_FALSE(smallest_enclosing_cone(std::vector<Vec3d>{Vec3d{}}));
  EXPECT_FALSE(smallest_enclosing_cone(std::vector<Vec3d>{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}}));
}

TEST(DirectionCone, IsMinimalAndDoesNotDependOnTheOrder) {
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    std::vector<Vec3d> points = scattered(300, 30, seed);
    // Tilt the set so the answer is not the pole.
    for (Vec3d& p : points) p = normalized(Vec3d{p.x + 0.3, p.y - 0.2 * seed, p.z});
    auto cone = smallest_enclosing_cone(points);
    ASSERT_TRUE(cone);
    EXPECT_NEAR(largest_angle(cone->axis, points), cone->half_angle_rad, 1e-12);
    // No axis on a fine grid around it does better.
    double best_grid = 10;
    const PlaneAxes t = plane_axes(SphereFrame{}, cone->axis);
    for (int i = -20; i <= 20; ++i) {
      for (int j = -20; j <= 20; ++j) {
        const Vec3d a = normalized(cone->axis + t.u * (i * 0.002) + t.v * (j * 0.002));
        best_grid = std::min(best_grid, largest_angle(a, points));
      }
    }
    EXPECT_LE(cone->half_angle_rad, best_grid + 1e-12);
    std::mt19937 rng(seed);
    for (int k = 0; k < 5; ++k) {
      std::shuffle(points.begin(), points.end(), rng);
      auto again = smallest_enclosing_cone(points);
      ASSERT_TRUE(again);
      EXPECT_EQ(std::bit_cast<std::uint64_t>(again->axis.x), std::bit_cast<std::uint64_t>(cone->axis.x));
      EXPECT_EQ(std::bit_cast<std::uint64_t>(again->axis.z), std::bit_cast<std::uint64_t>(cone->axis.z));
      EXPECT_EQ(again->half_angle_rad, cone->half_angle_rad);
    }
  }
}

TEST(DirectionCone, SupportCandidatesKeepTheConeAndAreFew) {
  const std::vector<Vec3d> points = scattered(20000, 22.5, 17);
  const std::vector<Vec3d> hull = cone_support_candidates(points, {0, 0, 1});
  EXPECT_LT(hull.size(), 400u);
  EXPECT_GE(hull.size(), 3u);
  auto full = smallest_enclosing_cone(points);
  auto reduced = smallest_enclosing_cone(hull);
  ASSERT_TRUE(full && reduced);
  EXPECT_NEAR(full->half_angle_rad, reduced->half_angle_rad, 1e-14);
  EXPECT_NEAR(angle_between(full->axis, reduced->axis), 0, 1e-12);
  // Every candidate is one of the inputs.
  for (const Vec3d& h : hull) {
    EXPECT_TRUE(std::any_of(points.begin(), points.end(), [&](const Vec3d& p) { return angle_between(p, h) < 1e-15; }));
  }
  // Directions too far from the centre are kept as they are.
  const std::vector<Vec3d> far{dir(89, 0), dir(10, 0), dir(10, 120), dir(10, 240), dir(2, 0)};
  const std::vector<Vec3d> kept = cone_support_candidates(far, {0, 0, 1});
  EXPECT_EQ(kept.size(), 4u);
}

// The candidates are the vertices of the set's hull: in their order, every direction lies on the inner side of each
// hull edge's great circle, and each candidate turns strictly (no candidate lies inside the others' hull).
void expect_hull(const std::vector<Vec3d>& points, const std::vector<Vec3d>& hull) {
  ASSERT_GE(hull.size(), 3u);
  const auto side = [](const Vec3d& a, const Vec3d& b, const Vec3d& p) { return dot(cross(a, b), p); };
  const double orientation = side(hull[0], hull[1], hull[2]) > 0 ? 1.0 : -1.0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vec3d& a = hull[i];
    const Vec3d& b = hull[(i + 1) % hull.size()];
    EXPECT_GT(orientation * side(a, b, hull[(i + 2) % hull.size()]), 0) << "candidate " << i;
    for (const Vec3d& p : points) ASSERT_GE(orientation * side(a, b, p), -1e-15) << "edge " << i;
  }
}

TEST(DirectionCone, SupportCandidatesOfADenseClusterAreItsHull) {
  // Many near-equal normals (a refined face's) with a few further out, and the same after a shuffle.
  std::vector<Vec3d> points = scattered(5000, 0.5, 3);
  for (const Vec3d& extra : {dir(3, 10), dir(2.5, 130), dir(2, 250), dir(1, 300)}) points.push_back(extra);
  const std::vector<Vec3d> hull = cone_support_candidates(points, {0, 0, 1});
  expect_hull(points, hull);
  std::mt19937 rng(5);
  std::shuffle(points.begin(), points.end(), rng);
  std::vector<Vec3d> again = cone_support_candidates(points, dir(1, 40));
  expect_hull(points, again);
  const auto bits = [](const Vec3d& v) { return std::tuple(std::bit_cast<std::uint64_t>(v.x), std::bit_cast<std::uint64_t>(v.y), std::bit_cast<std::uint64_t>(v.z)); };
  std::vector<std::tuple<std::uint64_t, std::uint64_t, std::uint64_t>> a, b;
  for (const Vec3d& v : hull) a.push_back(bits(v));
  for (const Vec3d& v : again) b.push_back(bits(v));
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_EQ(a, b) << "the same vertices about another centre and in another order";
}

}  // namespace
}  // namespace grain

namespace grain {
namespace {

// Normals of a cone's surface (all on one small circle) and of a cylinder's (on a great-circle arc): near-degenerate
// rims that made the incremental search run in cubic time (21 s on fandisk.obj's regions).
std::vector<Vec3d> on_circle(double radius_rad, double arc_rad, int count) {
  std::vector<Vec3d> out;
  for (int i = 0; i < count; ++i) {
    const double t = arc_rad * i / count;
    out.push_back({std::sin(radius_rad) * std::cos(t), std::sin(radius_rad) * std::sin(t), std::cos(radius_rad)});
  }
  return out;
}

TEST(DirectionCone, ManyDirectionsOnOneCircleGiveItsCone) {
  const double radius = 30.0 * std::numbers::pi / 180.0;
  const auto cone = smallest_enclosing_cone(on_circle(radius, 2 * std::numbers::pi, 4000));
  ASSERT_TRUE(cone.has_value());
  EXPECT_NEAR(cone->half_angle_rad, radius, 1e-6);
  EXPECT_NEAR(cone->axis.z, 1.0, 1e-6);
  // A cylinder's normals: a 120° arc of a great circle fits a cone of half its angle.
  const auto arc = smallest_enclosing_cone(on_circle(std::numbers::pi / 2, 2 * std::numbers::pi / 3, 4000));
  ASSERT_TRUE(arc.has_value());
  EXPECT_NEAR(arc->half_angle_rad, std::numbers::pi / 3 * 3999 / 4000, 1e-6);  // the arc's last point is at 3999/4000
}

}  // namespace
}  // namespace grain
