// The pull direction search's parts: the normal-area histogram, the candidates, the undercut raster, the census.
#include "grain/core/pull_direction.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace grain {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// Rotation by `deg` about the unit axis a (Rodrigues).
Vec3d rotate(Vec3d p, Vec3d a, double deg) {
  const double c = std::cos(deg * kDegree), s = std::sin(deg * kDegree);
  return p * c + cross(a, p) * s + a * (dot(a, p) * (1 - c));
}

void add_quad(std::vector<Triangle>& out, Vec3d a, Vec3d b, Vec3d c, Vec3d d) {  // counter-clockwise a b c d
  out.push_back({{vec_cast<float>(a), vec_cast<float>(b), vec_cast<float>(c)}});
  out.push_back({{vec_cast<float>(a), vec_cast<float>(c), vec_cast<float>(d)}});
}

// An upside-down tray: a 40 x 30 mm top at z = 10 and four walls down to z = 0 with 4, 6, 8 and 10 degrees of draft.
std::vector<Triangle> tray() {
  const double h = 10;
  const double ox[2] = {h * std::tan(4 * kDegree), h * std::tan(6 * kDegree)};  // x < 0, x > 0
  const double oy[2] = {h * std::tan(8 * kDegree), h * std::tan(10 * kDegree)};  // y < 0, y > 0
  const Vec3d t00{-20, -15, h}, t10{20, -15, h}, t11{20, 15, h}, t01{-20, 15, h};
  const Vec3d b00{-20 - ox[0], -15 - oy[0], 0}, b10{20 + ox[1], -15 - oy[0], 0}, b11{20 + ox[1], 15 + oy[1], 0},
      b01{-20 - ox[0], 15 + oy[1], 0};
  std::vector<Triangle> out;
  add_quad(out, t00, t10, t11, t01);
  add_quad(out, b00, b10, t10, t00);  // y < 0
  add_quad(out, b10, b11, t11, t10);  // x > 0
  add_quad(out, b11, b01, t01, t11);  // y > 0
  add_quad(out, b01, b00, t00, t01);  // x < 0
  return out;
}

std::vector<Triangle> rotated(const std::vector<Triangle>& in, Vec3d axis, double deg) {
  std::vector<Triangle> out;
  for (const Triangle& t : in) {
    Triangle r;
    for (int k = 0; k < 3; ++k) r.v[k] = vec_cast<float>(rotate(vec_cast<double>(t.v[k]), axis, deg));
    out.push_back(r);
  }
  return out;
}

NormalAreaHistogram histogram_of(const std::vector<Triangle>& triangles) {
  NormalAreaHistogram h;
  for (const Triangle& t : triangles) h.add(triangle_normal(t), triangle_area(t));
  return h;
}

double angle_deg(Vec3d a, Vec3d b) { return std::acos(std::min(1.0, std::abs(dot(a, b)))) / kDegree; }

TEST(PullDirection, HistogramCostIsExactForPlanarFaces) {
  const std::vector<Triangle> t = tray();
  const auto cells = histogram_of(t).cells();
  EXPECT_EQ(cells.size(), 5u);
  const Vec3d d = normalized(Vec3d{0.1, -0.05, 1});
  double reduced = 0, facing = 0;
  for (const Triangle& f : t) {
    facing += triangle_area(f) * dot(triangle_normal(f), d);
    if (pull_draft_deg(triangle_normal(f), d) < 7.0) reduced += triangle_area(f);
  }
  const PullCost cost = histogram_pull_cost(cells, d, 7.0);
  EXPECT_NEAR(cost.reduced_mm2, reduced, 1e-6);
  EXPECT_NEAR(cost.facing_mm2, std::abs(facing), 1e-6);
  EXPECT_GT(reduced, 0);
}

TEST(PullDirection, CanonicalPullNamesBothSignsOnce) {
  EXPECT_EQ(canonical_pull({0, 0, -1}), (Vec3d{0, 0, 1}));
  EXPECT_EQ(canonical_pull({1, -2, 0}), (Vec3d{-1, 2, 0}));
  EXPECT_EQ(canonical_pull({-3, 0, 0}), (Vec3d{3, 0, 0}));
}

// The tray needs its walls' 4 degrees at most: with 3 required, every direction within 1 degree of its axis is free
// of reduced depth, and the tie-break (the area facing the pull) centres the choice on the axis, wherever it points.
TEST(PullDirection, CandidatesFindTheTrayAxisWhereverItPoints) {
  for (const auto& [axis, deg] : {std::pair{Vec3d{1, 0, 0}, 0.0}, std::pair{normalized(Vec3d{1, 2, 0.5}), 71.0},
                                  std::pair{normalized(Vec3d{-0.3, 1, 0.2}), 133.0}}) {
    const std::vector<Triangle> t = rotated(tray(), axis, deg);
    const std::vector<Vec3d> c = pull_candidates(histogram_of(t), 3.0);
    ASSERT_FALSE(c.empty());
    EXPECT_LT(angle_deg(c.front(), rotate({0, 0, 1}, axis, deg)), 2.0) << deg;
    // The axes are always among the candidates, so the choice is never worse than the best of them.
    for (const Vec3d a : {Vec3d{0, 0, 1}, Vec3d{0, 1, 0}, Vec3d{1, 0, 0}}) {
      EXPECT_TRUE(std::any_of(c.begin(), c.end(), [&](Vec3d d) { return angle_deg(d, a) < 0.011; }));
    }
  }
}

// A 20 x 20 plate at z = 10 over a 4 x 4 pad at z = 0, and a second pad beside the plate's shadow: along +z the
// first pad is in undercut, the second is not, nor is the plate.
TEST(PullDirection, RasterFindsWhatLiesUnderAnOverhang) {
  std::vector<Triangle> part;
  add_quad(part, {-10, -10, 10}, {10, -10, 10}, {10, 10, 10}, {-10, 10, 10});
  add_quad(part, {-2, -2, 0}, {2, -2, 0}, {2, 2, 0}, {-2, 2, 0});
  add_quad(part, {20, -2, 0}, {24, -2, 0}, {24, 2, 0}, {20, 2, 0});
  PullRaster raster({0, 0, 1}, {-10, -10, 0}, {24, 10, 10}, 128);
  for (const Triangle& t : part) raster.add(t);
  for (std::size_t k = 0; k < part.size(); ++k) {
    EXPECT_EQ(raster.covered(part[k], triangle_normal(part[k])), k == 2 || k == 3) << k;
  }
  PullCensus census{.direction = {0, 0, 1}};
  for (const Triangle& t : part) census.add(t, raster, 6.0);
  EXPECT_NEAR(census.cost().undercut_mm2, 16.0, 1e-9);
  EXPECT_NEAR(census.cost().reduced_mm2, 0.0, 1e-9);
}

// The tray's drafted walls lean away from the pull: none of them is in undercut, at a coarse or a fine raster, and
// every face is in one draft class or in undercut.
TEST(PullDirection, DraftedWallsAreNotUndercutAndEveryFaceIsCounted) {
  const std::vector<Triangle> t = rotated(tray(), normalized(Vec3d{1, 1, 0}), 30);
  const Vec3d d = rotate({0, 0, 1}, normalized(Vec3d{1, 1, 0}), 30);
  for (const int cells : {16, 512}) {
    PullRaster raster(d, {-40, -40, -40}, {40, 40, 40}, cells);
    for (const Triangle& f : t) raster.add(f);
    PullCensus census{.direction = d};
    for (const Triangle& f : t) census.add(f, raster, 5.0);
    EXPECT_EQ(census.undercut, 0) << cells;
    AreaUnits sum = census.undercut;
    for (const AreaUnits a : census.classes) sum += a;
    EXPECT_EQ(sum, census.total);
    // The 4-degree wall (x < 0) is below 5 degrees: reduced, and in the 3-5 degree class.
    const double wall = triangle_area(t[8]) + triangle_area(t[9]);
    EXPECT_NEAR(census.cost().reduced_mm2, wall, 1e-3);
    EXPECT_NEAR(area_mm2(census.classes[3]), wall, 1e-3);
  }
}

}  // namespace
}  // namespace grain
