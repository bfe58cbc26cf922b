// The Gaussian-sphere bins: the paper's cap bounds (4x8: 8.2 %, 12x12 both directions: 1.2 %), every direction in
// exactly one bin within its radius, centres in their own bins, HEALPix's count and equal areas, the frame rules.
#include "grain/core/normal_bins.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace grain {
namespace {

constexpr double kPi = std::numbers::pi;

NormalBins make_bins(std::string_view spec, Vec3d eject = {0, 0, 1}) {
  auto parsed = parse_bin_spec(spec);
  EXPECT_TRUE(parsed.ok()) << spec;
  auto bins = NormalBins::create(parsed.value(), eject);
  EXPECT_TRUE(bins.ok());
  return bins.value();
}

Vec3d dir_of(double theta_deg, double phi_deg) {
  const double t = theta_deg * kPi / 180, p = phi_deg * kPi / 180;
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}

// Uniform random unit vectors (Marsaglia): z uniform in [-1, 1], φ uniform.
std::vector<Vec3d> random_directions(std::size_t n, std::uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), phi(0.0, 2 * kPi);
  std::vector<Vec3d> out(n);
  for (Vec3d& d : out) {
    const double z = u(rng), a = phi(rng), s = std::sqrt(1 - z * z);
    d = {s * std::cos(a), s * std::sin(a), z};
  }
  return out;
}

TEST(NormalBins, PaperCapBoundsOf4x8And12x12) {
  const NormalBins b48 = make_bins("latlong:4x8");
  EXPECT_TRUE(b48.is_cap(0));
  EXPECT_NEAR(b48.max_angle_rad(0), 22.5 * kPi / 180, 1e-15);
  EXPECT_NEAR(elongation_percent(b48.max_angle_rad(0)), 8.239, 0.001);  // the paper's 8.2 %
  EXPECT_EQ(std::round(elongation_percent(b48.max_angle_rad(0)) * 10) / 10, 8.2);
  const NormalBins b12 = make_bins("latlong:12x12");
  EXPECT_NEAR(b12.max_angle_rad(0), 7.5 * kPi / 180, 1e-15);
  EXPECT_NEAR(elongation2_percent(b12.max_angle_rad(0)), 1.2203, 0.0001);  // the paper's 1.2 %
  EXPECT_EQ(std::round(elongation2_percent(b12.max_angle_rad(0)) * 10) / 10, 1.2);
}

TEST(NormalBins, LatLongCountsCapBandsAndBottomCap) {
  const NormalBins b = make_bins("latlong:4x8");
  EXPECT_EQ(b.bin_count(), 2u + 6u * 8u);
  EXPECT_EQ(b.bin_of({0, 0, 1}), 0u);
  EXPECT_EQ(b.bin_of({0, 0, -1}), b.bin_count() - 1);
  EXPECT_TRUE(b.is_cap(b.bin_count() - 1));
  EXPECT_FALSE(b.is_cap(1));
  // 30° from the pole, longitude 10°: band 1, column 0. Longitude 100°: column 2.
  const auto dir = [](double theta_deg, double phi_deg) {
    const double t = theta_deg * kPi / 180, p = phi_deg * kPi / 180;
    return Vec3d{std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
  };
  EXPECT_EQ(b.bin_of(dir(30, 10)), 1u);
  EXPECT_EQ(b.bin_of(dir(30, 100)), 3u);
  EXPECT_EQ(b.bin_of(dir(50, 359)), 1u + 8u + 7u);
  EXPECT_EQ(b.bin_of(dir(100, 10)), 1u + 3u * 8u);  // past the equator: undercuts have bins too
  // Non-unit directions bin like their unit vectors.
  EXPECT_EQ(b.bin_of(dir(50, 200) * 7.0), b.bin_of(dir(50, 200)));
}

TEST(NormalBins, LongitudeZeroFollowsTheFrameRule) {
  // Eject +Y: pole +Y, x axis = +X projected (stays +X), y axis = pole × x = -Z.
  const NormalBins b = make_bins("latlong:4x8", {0, 5, 0});
  EXPECT_NEAR(b.frame().pole.y, 1.0, 1e-15);
  EXPECT_NEAR(b.frame().x.x, 1.0, 1e-15);
  EXPECT_NEAR(b.frame().y.z, -1.0, 1e-15);
  // Eject +X: the reference falls back to +Y.
  auto f = make_sphere_frame({1, 0, 0});
  ASSERT_TRUE(f.ok());
  EXPECT_NEAR(f.value().x.y, 1.0, 1e-15);
  EXPECT_NEAR(f.value().y.z, 1.0, 1e-15);
  EXPECT_FALSE(make_sphere_frame({0, 0, 0}).ok());
  EXPECT_FALSE(make_sphere_frame({std::nan(""), 0, 1}).ok());
}

class EveryScheme : public ::testing::TestWithParam<const char*> {};

TEST_P(EveryScheme, EveryDirectionIsWithinItsBinsRadiusAndCentresBinIntoTheirOwnBin) {
  const NormalBins bins = make_bins(GetParam(), {0.3, -0.2, 1.0});
  const std::uint32_t n = bins.bin_count();
  std::vector<double> radius(n);
  std::vector<Vec3d> centre(n);
  for (std::uint32_t b = 0; b < n; ++b) {
    centre[b] = bins.centre(b);
    radius[b] = bins.max_angle_rad(b);
    ASSERT_NEAR(norm(centre[b]), 1.0, 1e-12);
    ASSERT_EQ(bins.bin_of(centre[b]), b) << GetParam() << " bin " << b;
    ASSERT_LT(radius[b], kPi / 2) << b;
  }
  std::vector<double> widest(n, 0.0);
  for (const Vec3d& d : random_directions(200000, 11)) {
    const std::uint32_t b = bins.bin_of(d);
    ASSERT_LT(b, n);
    const double angle = angle_between(d, centre[b]);
    ASSERT_LE(angle, radius[b] + 1e-12) << GetParam() << " bin " << b;
    widest[b] = std::max(widest[b], angle);
  }
  // The radius is tight: random samples come close to it in most bins (within 15 % for bins with many samples).
  std::size_t tight = 0;
  for (std::uint32_t b = 0; b < n; ++b) tight += widest[b] > 0.85 * radius[b] ? 1 : 0;
  EXPECT_GT(tight, n * 9 / 10) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Schemes, EveryScheme,
                         ::testing::Values("latlong:2x3", "latlong:4x8", "latlong:12x12", "latlong:7x5", "healpix:1",
                                           "healpix:2", "healpix:5", "healpix:8"));

TEST(NormalBins, LatLongCellRadiusIsExactAtTheCorners) {
  // Dense sampling of a 4x8 band-1 cell never exceeds the radius, and its corner attains it.
  const NormalBins b = make_bins("latlong:4x8");
  const Vec3d c = b.centre(1);
  const double r = b.max_angle_rad(1);
  double worst = 0;
  for (int i = 0; i <= 200; ++i) {
    for (int j = 0; j <= 200; ++j) {
      const double t = (22.5 + 22.5 * i / 200.0) * kPi / 180, p = (45.0 * j / 200.0) * kPi / 180;
      worst = std::max(worst, angle_between(c, {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)}));
    }
  }
  EXPECT_LE(worst, r + 1e-14);
  EXPECT_NEAR(worst, r, 1e-12);
  // The minimax centre does better than the cell's centre by parameters, (33.75°, 22.5°).
  const Vec3d mid = dir_of(33.75, 22.5);
  double mid_worst = 0;
  for (const double t : {22.5, 45.0}) {
    for (const double p : {0.0, 45.0}) mid_worst = std::max(mid_worst, angle_between(mid, dir_of(t, p)));
  }
  EXPECT_LT(r, mid_worst - 1e-3);
}

TEST(NormalBins, HealpixHasTwelveNsideSquaredEqualAreaBins) {
  for (const std::uint32_t nside : {1u, 2u, 4u}) {
    const NormalBins bins = make_bins("healpix:" + std::to_string(nside));
    const std::uint32_t n = bins.bin_count();
    ASSERT_EQ(n, 12 * nside * nside);
    const std::size_t samples = 4000 * static_cast<std::size_t>(n);
    std::vector<std::size_t> count(n, 0);
    for (const Vec3d& d : random_directions(samples, 3 + nside)) ++count[bins.bin_of(d)];
    // Counts are binomial(samples, 1/n): chi-square with n - 1 degrees of freedom, and no bin beyond 5 sigma.
    const double expected = static_cast<double>(samples) / n;
    double chi2 = 0;
    for (const std::size_t c : count) {
      const double d = static_cast<double>(c) - expected;
      chi2 += d * d / expected;
      EXPECT_LT(std::abs(d), 5 * std::sqrt(expected)) << "healpix:" << nside;
    }
    // Mean n - 1, standard deviation sqrt(2 (n - 1)): 6 sigma above the mean.
    EXPECT_LT(chi2, (n - 1) + 6 * std::sqrt(2.0 * (n - 1))) << "healpix:" << nside;
  }
  // LatLong bins are not equal-area: the cap of 4x8 holds far more than a band-3 cell.
  const NormalBins ll = make_bins("latlong:4x8");
  std::vector<std::size_t> count(ll.bin_count(), 0);
  for (const Vec3d& d : random_directions(100000, 5)) ++count[ll.bin_of(d)];
  EXPECT_GT(count[0], 2 * count[1]);  // cap 0.478 sr, a band-1 cell 0.170 sr
}

TEST(NormalBins, HealpixBinIndexIsDeterministicAndMatchesKnownPixels) {
  const NormalBins bins = make_bins("healpix:4");
  // The poles are corners of the four polar base pixels: the north pole lands in one of faces 0-3 at their
  // north corner (i = j = NSIDE - 1).
  const std::uint32_t north = bins.bin_of({0, 0, 1});
  EXPECT_LT(north / 16, 4u);
  EXPECT_EQ(north % 16, 15u);
  const std::uint32_t south = bins.bin_of({0, 0, -1});
  EXPECT_GE(south / 16, 8u);
  EXPECT_EQ(south % 16, 0u);
  // On the equator at φ = 0 lies the centre of equatorial base pixel 4 (a corner of four pixels for even NSIDE).
  EXPECT_EQ(bins.bin_of({1, 0, 0}) / 16, 4u);
  EXPECT_EQ(bins.bin_of({0, 1, 0}) / 16, 5u);
  // Same inputs, same bins.
  const std::vector<Vec3d> dirs = random_directions(1000, 9);
  std::vector<std::uint32_t> first;
  for (const Vec3d& d : dirs) first.push_back(bins.bin_of(d));
  for (std::size_t i = 0; i < dirs.size(); ++i) ASSERT_EQ(bins.bin_of(dirs[i]), first[i]);
  // z = 2/3 is the polar/equatorial boundary: nearby directions on either side bin consistently with the centres.
  const double z = 2.0 / 3.0, s = std::sqrt(1 - z * z);
  for (const double dz : {-1e-9, 0.0, 1e-9}) {
    const Vec3d d{s * std::cos(0.3), s * std::sin(0.3), z + dz};
    EXPECT_LE(angle_between(d, bins.centre(bins.bin_of(d))), bins.max_angle_rad(bins.bin_of(d)) + 1e-12);
  }
}

TEST(NormalBins, ParsesAndNamesSpecsAndRefusesBadOnes) {
  auto ok = parse_bin_spec("latlong:12x12");
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(bin_spec_name(ok.value()), "latlong:12x12");
  auto hp = parse_bin_spec("healpix:16");
  ASSERT_TRUE(hp.ok());
  EXPECT_EQ(hp.value().nside, 16u);
  EXPECT_EQ(bin_spec_name(hp.value()), "healpix:16");
  for (const char* bad : {"latlong:1x8", "latlong:4x2", "latlong:4", "latlong:x8", "latlong:4x8x", "healpix:0",
                          "healpix:", "healpix:2000", "grid:4", "", "latlong:-4x8", "healpix:4.5"}) {
    auto r = parse_bin_spec(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find("`bins`"), std::string::npos) << r.error().message;
  }
}

TEST(Elongation, FormulasOfEquation41) {
  EXPECT_DOUBLE_EQ(elongation_percent(0), 0);
  EXPECT_NEAR(elongation_percent(kPi / 3), 100, 1e-12);  // 1/cos 60° = 2
  EXPECT_NEAR(elongation2_percent(kPi / 3), 100 * std::sqrt(2.0), 1e-12);
  EXPECT_TRUE(std::isinf(elongation_percent(kPi / 2)));
  EXPECT_TRUE(std::isinf(elongation_percent(2.0)));
}

TEST(PlaneAxes, OneRuleGivesRightHandedAxesThatDoNotTurnBetweenNearbyNormals) {
  auto f = make_sphere_frame({0, 0, 1});
  ASSERT_TRUE(f.ok());
  for (const Vec3d n : {Vec3d{0, 0, 1}, normalized(Vec3d{0.3, 0.1, 1}), normalized(Vec3d{0, 1, 0.2}),
                        normalized(Vec3d{1, 0, 0.1}), Vec3d{0, 0, -1}}) {
    const PlaneAxes a = plane_axes(f.value(), n);
    EXPECT_NEAR(norm(a.u), 1, 1e-12);
    EXPECT_NEAR(dot(a.u, n), 0, 1e-12);
    EXPECT_NEAR(dot(a.v, n), 0, 1e-12);
    EXPECT_NEAR(dot(cross(a.u, a.v), n), 1, 1e-12);
  }
  // Top: u = +X. Two nearby tilted normals: u turns by less than the tilt difference.
  EXPECT_NEAR(plane_axes(f.value(), {0, 0, 1}).u.x, 1, 1e-15);
  const PlaneAxes a = plane_axes(f.value(), normalized(Vec3d{0.2, 0.3, 1}));
  const PlaneAxes b = plane_axes(f.value(), normalized(Vec3d{0.21, 0.31, 1}));
  EXPECT_GT(dot(a.u, b.u), std::cos(0.02));
  // Walls facing +X fall back to +Y.
  EXPECT_NEAR(plane_axes(f.value(), normalized(Vec3d{1, 0, 0.05})).u.y, 1, 1e-12);
}

}  // namespace
}  // namespace grain
