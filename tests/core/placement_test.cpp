// The placement search: exact recovery of cut-out templates, agreement with direct sums and with an exhaustive
// search, the tolerance's spread, thread-count independence, edge sizes and refused inputs; and the same on the torus
// (a tileable texture): templates across the edges and larger than the texture, and the pyramid's even sides.
#include "grain/core/placement.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include "grain/core/procedural_grain.hpp"
#include "grain/core/quilting.hpp"

namespace grain {
namespace {

using quilting::QuiltRng;

HeightMap leather(std::int32_t size, std::uint64_t seed) {
  auto map = make_procedural_grain({.kind = ProceduralGrainKind::Leather, .size_px = size, .seed = seed});
  EXPECT_TRUE(map.ok());
  return std::move(map).value();
}

// Low-frequency waves: a texture whose coarse levels predict the fine errors well.
HeightMap smooth_texture(std::int32_t size, double phase) {
  HeightMap map = HeightMap::create(size, size, 0.05).value();
  for (std::int32_t y = 0; y < size; ++y) {
    for (std::int32_t x = 0; x < size; ++x) {
      const double u = x / 23.0;
      const double v = y / 31.0;
      map.at(x, y) = static_cast<float>(std::sin(u + phase) * std::cos(0.7 * v) + 0.5 * std::sin(0.37 * u + 0.9 * v) +
                                        0.3 * std::cos(0.23 * u - 0.41 * v + 2.0 * phase));
    }
  }
  return map;
}

double unit(QuiltRng& rng) { return static_cast<double>(rng.next() >> 11) * 0x1.0p-53; }

// A template of the texture at (x0, y0): a random `density` of the pixels carry a random weight in [0.5, 2] and
// the texture's height there plus uniform noise of +-noise. The texture is read modulo its size, so on the torus a
// template may straddle its edges or exceed it.
PlacementTemplate cut_out(const HeightMap& texture, std::int32_t x0, std::int32_t y0, std::int32_t width,
                          std::int32_t height, double density, double noise, std::uint64_t seed) {
  QuiltRng rng(seed);
  PlacementTemplate t{width, height, std::vector<double>(std::size_t(width) * std::size_t(height), 0.0),
                      std::vector<double>(std::size_t(width) * std::size_t(height), 0.0)};
  for (std::int32_t y = 0; y < height; ++y) {
    for (std::int32_t x = 0; x < width; ++x) {
      if (unit(rng) >= density) continue;
      const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
      t.weight[i] = 0.5 + 1.5 * unit(rng);
      const float h = texture.at((x0 + x) % texture.width(), (y0 + y) % texture.height());
      t.weighted_value[i] = t.weight[i] * (h + noise * (2.0 * unit(rng) - 1.0));
    }
  }
  return t;
}

Placement place(const HeightMap& texture, const PlacementTemplate& t, const PlacementOptions& o, std::uint64_t seed) {
  QuiltRng rng = QuiltRng::for_stream(seed, 7);
  auto r = find_placement(texture, t, o, rng);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? r.value() : Placement{};
}

PlacementOptions exhaustive(double tolerance) {
  PlacementOptions o;
  o.tolerance = tolerance;
  o.max_levels = 1;
  o.max_coarse_work = ~std::uint64_t{0};
  return o;
}

// An independent sum (pixels column by column, in long double) of the documented error, the texture read modulo its
// size (the torus; the identity for an offset that keeps the template inside).
double brute_force_error(const HeightMap& texture, const PlacementTemplate& t, std::int32_t ox, std::int32_t oy) {
  long double sum = 0.0L;
  long double weight = 0.0L;
  for (std::int32_t x = 0; x < t.width; ++x) {
    for (std::int32_t y = 0; y < t.height; ++y) {
      const std::size_t i = std::size_t(y) * std::size_t(t.width) + std::size_t(x);
      if (t.weight[i] == 0.0) continue;
      const float h = texture.at((ox + x) % texture.width(), (oy + y) % texture.height());
      const long double d = static_cast<long double>(h) - t.weighted_value[i] / t.weight[i];
      sum += t.weight[i] * d * d;
      weight += t.weight[i];
    }
  }
  return static_cast<double>(sum / weight);
}

TEST(Placement, FindsACutOutTemplateExactlyByExhaustiveSearch) {
  const HeightMap texture = leather(512, 4);
  const PlacementTemplate t = cut_out(texture, 301, 77, 24, 24, 0.25, 0.0, 11);
  const Placement p = place(texture, t, exhaustive(0.0), 1);
  EXPECT_EQ(p.offset_x, 301);
  EXPECT_EQ(p.offset_y, 77);
  EXPECT_EQ(p.levels, 1);
  EXPECT_EQ(p.evaluated_offsets, std::size_t(489) * 489);
  EXPECT_EQ(p.candidate_count, 1u);
  EXPECT_LT(p.error, 1e-20);
}

TEST(Placement, FindsACutOutTemplateExactlyCoarseToFine) {
  const HeightMap texture = leather(512, 5);
  for (const auto& [x0, y0] : {std::pair{333, 141}, std::pair{0, 0}, std::pair{416, 416}, std::pair{17, 290}}) {
    const PlacementTemplate t = cut_out(texture, x0, y0, 96, 96, 0.25, 0.0, 12);
    const Placement p = place(texture, t, PlacementOptions{.tolerance = 0.0}, 2);
    EXPECT_EQ(p.offset_x, x0);
    EXPECT_EQ(p.offset_y, y0);
    EXPECT_GE(p.levels, 3);
    EXPECT_LT(p.evaluated_offsets, std::size_t(417) * 417 / 10);
    EXPECT_LT(p.error, 1e-20);
  }
}

// A template too small for coarse levels over a large texture: a lattice of offsets, refined by halving its step.
// It evaluates a small share of the offsets and still lands among the best of them.
TEST(Placement, ASmallTemplateSearchesALatticeAndFindsAnOffsetAmongTheBest) {
  const HeightMap texture = leather(512, 7);
  const PlacementTemplate t = cut_out(texture, 301, 77, 16, 16, 1.0, 0.02, 13);
  PlacementOptions o{.tolerance = 0.0};
  o.max_coarse_work = std::uint64_t{1} << 14;
  const Placement p = place(texture, t, o, 3);
  EXPECT_EQ(p.levels, 1);  // under max_exhaustive_work: no coarse level, the lattice is on the texture itself
  EXPECT_LT(p.evaluated_offsets, 2000u);
  std::vector<double> all;
  for (std::int32_t y = 0; y + t.height <= texture.height(); ++y) {
    for (std::int32_t x = 0; x + t.width <= texture.width(); ++x) all.push_back(placement_error(texture, t, x, y));
  }
  std::sort(all.begin(), all.end());
  EXPECT_LE(p.error, all[all.size() / 200]) << "within the best 0.5 % of " << all.size() << " offsets";
  EXPECT_NEAR(p.error, placement_error(texture, t, p.offset_x, p.offset_y), 0.0);
  // Every offset of the coarse level, by contrast, when the work allows it.
  o.max_coarse_work = ~std::uint64_t{0};
  EXPECT_GT(place(texture, t, o, 3).evaluated_offsets, 0u);
  PlacementOptions bad;
  bad.max_coarse_work = 0;
  quilting::QuiltRng rng = quilting::QuiltRng::for_stream(1, 1);
  EXPECT_EQ(find_placement(texture, t, bad, rng).error().code, ErrorCode::InvalidArgument);
}

TEST(Placement, RefinesTheFourByFourChildrenOfEachCandidate) {
  const HeightMap texture = leather(256, 5);
  PlacementOptions o{.tolerance = 0.0, .min_candidates = 1, .max_candidates = 1};
  o.max_levels = 2;
  o.max_exhaustive_work = 0;
  // One coarse candidate, c = floor or ceil of half the offset: its children 2c - 1 .. 2c + 2 hold the offset.
  for (const auto& [x0, y0, children] :
       {std::tuple{133, 41, 16u}, std::tuple{134, 42, 16u}, std::tuple{0, 0, 9u}, std::tuple{208, 208, 4u}}) {
    const PlacementTemplate t = cut_out(texture, x0, y0, 48, 48, 0.3, 0.0, 21);
    const Placement p = place(texture, t, o, 8);
    EXPECT_EQ(p.levels, 2);
    EXPECT_EQ(p.offset_x, x0);
    EXPECT_EQ(p.offset_y, y0);
    EXPECT_EQ(p.evaluated_offsets, children) << x0 << ", " << y0;
  }
}

TEST(Placement, ErrorAgreesWithBruteForceAndPlacementError) {
  const HeightMap texture = leather(64, 6);
  QuiltRng values(3);
  PlacementTemplate t = cut_out(texture, 0, 0, 13, 9, 0.4, 0.0, 13);
  for (std::size_t i = 0; i < t.weight.size(); ++i) t.weighted_value[i] = t.weight[i] * unit(values);  // unrelated
  for (const auto& [x, y] : {std::pair{0, 0}, std::pair{51, 55}, std::pair{20, 31}}) {
    EXPECT_NEAR(placement_error(texture, t, x, y), brute_force_error(texture, t, x, y), 1e-13);
  }
  const Placement p = place(texture, t, exhaustive(0.0), 3);
  double best = std::numeric_limits<double>::infinity();
  for (std::int32_t y = 0; y + t.height <= 64; ++y) {
    for (std::int32_t x = 0; x + t.width <= 64; ++x) best = std::min(best, placement_error(texture, t, x, y));
  }
  EXPECT_EQ(p.best_error, best);
  EXPECT_EQ(p.error, placement_error(texture, t, p.offset_x, p.offset_y));
}

TEST(Placement, ExhaustiveChoiceIsSelectWithinToleranceInRasterOrder) {
  const HeightMap texture = leather(48, 7);
  const PlacementTemplate t = cut_out(texture, 5, 5, 10, 10, 0.5, 0.3, 14);
  const std::int32_t ox = 48 - 10 + 1;
  std::vector<double> errors;
  for (std::int32_t y = 0; y < ox; ++y) {
    for (std::int32_t x = 0; x < ox; ++x) errors.push_back(placement_error(texture, t, x, y));
  }
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    QuiltRng expected_rng = QuiltRng::for_stream(seed, 7);
    const auto expected = quilting::select_within_tolerance(errors, 0.5, expected_rng);
    ASSERT_TRUE(expected.has_value());
    const Placement p = place(texture, t, exhaustive(0.5), seed);
    EXPECT_EQ(std::size_t(p.offset_y) * std::size_t(ox) + std::size_t(p.offset_x), expected->index);
    EXPECT_EQ(p.candidate_count, expected->candidate_count);
    EXPECT_EQ(p.error, errors[expected->index]);
  }
}

TEST(Placement, CoarseToFineFindsTheGlobalBestOnSmoothTextures) {
  for (int k = 0; k < 3; ++k) {
    const HeightMap texture = smooth_texture(192, 0.4 * k);
    // Heights from another smooth texture: the best offset is not an exact copy.
    const HeightMap other = smooth_texture(192, 0.4 * k + 0.15);
    const PlacementTemplate t = cut_out(other, 40 + 30 * k, 90 - 20 * k, 48, 40, 0.3, 0.02, 15 + std::uint64_t(k));
    PlacementOptions coarse{.tolerance = 0.0};
    coarse.max_exhaustive_work = std::uint64_t{1} << 16;  // forces a pyramid on this small input
    const Placement fast = place(texture, t, coarse, 4);
    const Placement full = place(texture, t, exhaustive(0.0), 4);
    EXPECT_GE(fast.levels, 3);
    EXPECT_EQ(fast.offset_x, full.offset_x);
    EXPECT_EQ(fast.offset_y, full.offset_y);
    EXPECT_EQ(fast.best_error, full.best_error);
    EXPECT_GT(full.best_error, 0.0);
  }
}

struct Spread {
  std::set<std::pair<std::int32_t, std::int32_t>> offsets;
  std::int32_t min_x = 1 << 30, max_x = -1, min_y = 1 << 30, max_y = -1;
  double mean_error = 0.0;
  double max_best_error = 0.0;
  std::size_t max_evaluated = 0;
};

Spread spread_over_seeds(const HeightMap& texture, const PlacementTemplate& t, const PlacementOptions& o,
                         int seeds) {
  Spread s;
  for (int seed = 0; seed < seeds; ++seed) {
    const Placement p = place(texture, t, o, std::uint64_t(seed));
    s.offsets.insert({p.offset_x, p.offset_y});
    s.min_x = std::min(s.min_x, p.offset_x);
    s.max_x = std::max(s.max_x, p.offset_x);
    s.min_y = std::min(s.min_y, p.offset_y);
    s.max_y = std::max(s.max_y, p.offset_y);
    s.mean_error += p.error / seeds;
    s.max_best_error = std::max(s.max_best_error, p.best_error);
    s.max_evaluated = std::max(s.max_evaluated, p.evaluated_offsets);
  }
  return s;
}

TEST(Placement, LargeToleranceSpreadsOffsetsOverTheTexture) {
  const HeightMap texture = leather(256, 8);
  const PlacementTemplate t = cut_out(texture, 100, 60, 40, 40, 0.3, 0.05, 16);
  PlacementOptions o{.tolerance = 0.0};
  o.max_exhaustive_work = std::uint64_t{1} << 18;
  const Spread tight = spread_over_seeds(texture, t, o, 8);
  o.tolerance = 1e9;
  const Spread loose = spread_over_seeds(texture, t, o, 16);
  ASSERT_EQ(tight.offsets.size(), 1u);
  EXPECT_EQ(*tight.offsets.begin(), std::pair(100, 60));
  EXPECT_GE(loose.offsets.size(), 14u);
  EXPECT_GT(loose.max_x - loose.min_x, 216 / 2);  // 217 offsets per axis
  EXPECT_GT(loose.max_y - loose.min_y, 216 / 2);
  EXPECT_GT(loose.mean_error, 10.0 * tight.mean_error);
  EXPECT_LE(loose.max_evaluated, o.max_candidates * 16);  // the coarse sample is capped
  // ... and always holds the lowest coarse offsets, so the best offset is still evaluated at every seed.
  EXPECT_EQ(loose.max_best_error, tight.max_best_error);
  // Without a pyramid the huge tolerance is a uniform choice among all offsets.
  const Spread flat = spread_over_seeds(texture, t, exhaustive(1e9), 4);
  EXPECT_EQ(flat.offsets.size(), 4u);
}

TEST(Placement, SameResultAtOneAndTwoThreads) {
  const HeightMap texture = leather(256, 9);
  const PlacementTemplate t = cut_out(texture, 33, 150, 64, 48, 0.2, 0.1, 17);
  for (const double tolerance : {0.0, 0.3, 1e9}) {
    for (const std::int32_t max_levels : {1, 16}) {
      PlacementOptions o{.tolerance = tolerance};
      o.max_levels = max_levels;
      o.max_exhaustive_work = std::uint64_t{1} << 18;
      Placement one, two;
      tbb::task_arena(1).execute([&] { one = place(texture, t, o, 5); });
      tbb::task_arena(2).execute([&] { two = place(texture, t, o, 5); });
      EXPECT_EQ(one.offset_x, two.offset_x);
      EXPECT_EQ(one.offset_y, two.offset_y);
      EXPECT_EQ(one.error, two.error);
      EXPECT_EQ(one.best_error, two.best_error);
      EXPECT_EQ(one.candidate_count, two.candidate_count);
      EXPECT_EQ(one.evaluated_offsets, two.evaluated_offsets);
      EXPECT_EQ(one.levels, max_levels == 1 ? 1 : 3);
      EXPECT_EQ(one.levels, two.levels);
    }
  }
}

TEST(Placement, TemplateOfTheTextureSizeHasOneOffset) {
  for (const std::int32_t size : {64, 63}) {
    const HeightMap texture = leather(size, 10);
    const PlacementTemplate t = cut_out(texture, 0, 0, size, size, 0.5, 0.1, 18);
    PlacementOptions o;
    o.max_exhaustive_work = 0;  // asks for every level the sizes allow
    const Placement p = place(texture, t, o, 6);
    EXPECT_EQ(p.offset_x, 0);
    EXPECT_EQ(p.offset_y, 0);
    EXPECT_EQ(p.evaluated_offsets, 1u);
    EXPECT_EQ(p.candidate_count, 1u);
    // 64 -> 32 -> 16 -> 8 px; an odd texture cannot hold the rounded-up coarse template.
    EXPECT_EQ(p.levels, size == 64 ? 4 : 1);
    EXPECT_EQ(p.error, placement_error(texture, t, 0, 0));
  }
}

TEST(Placement, OnePixelTemplateFindsTheNearestValue) {
  HeightMap texture = HeightMap::create(40, 30, 0.05).value();
  for (std::int32_t y = 0; y < 30; ++y) {
    for (std::int32_t x = 0; x < 40; ++x) texture.at(x, y) = static_cast<float>((y * 40 + x) * 37 % 1200) / 1200.0f;
  }
  const PlacementTemplate t{1, 1, {2.0}, {2.0 * (texture.at(17, 23) + 1e-5)}};
  const Placement p = place(texture, t, PlacementOptions{.tolerance = 0.0}, 7);
  EXPECT_EQ(p.offset_x, 17);
  EXPECT_EQ(p.offset_y, 23);
  EXPECT_EQ(p.levels, 1);
  EXPECT_EQ(p.evaluated_offsets, 1200u);
}

TEST(Placement, AllEqualTextureTiesAreChosenInRasterOrder) {
  const HeightMap texture = HeightMap::create(50, 40, 0.05, 0.25f).value();
  PlacementTemplate t = cut_out(texture, 0, 0, 12, 10, 0.5, 0.0, 19);
  const std::size_t offsets = std::size_t(39) * 31;
  for (std::uint64_t seed = 0; seed < 4; ++seed) {
    QuiltRng expected_rng = QuiltRng::for_stream(seed, 7);
    const std::vector<double> zeros(offsets, 0.0);
    const auto expected = quilting::select_within_tolerance(zeros, 0.0, expected_rng);
    const Placement p = place(texture, t, PlacementOptions{.tolerance = 0.0}, seed);
    EXPECT_EQ(std::size_t(p.offset_y) * 39 + std::size_t(p.offset_x), expected->index);
    EXPECT_EQ(p.candidate_count, offsets);
    EXPECT_EQ(p.error, 0.0);
    // Coarse to fine: every coarse offset ties, so the kept ones are a sample; still an exact tie.
    PlacementOptions coarse{.tolerance = 0.0};
    coarse.max_exhaustive_work = 0;
    coarse.min_coarse_side_px = 4;  // 12x10 -> 6x5, not 3x3
    const Placement c = place(texture, t, coarse, seed);
    EXPECT_EQ(c.levels, 2);
    EXPECT_EQ(c.error, 0.0);
    EXPECT_EQ(c.candidate_count, c.evaluated_offsets);
  }
}

TEST(Placement, PreparedTextureGivesTheSameResultAndHoldsTheBoxPyramid) {
  const HeightMap texture = leather(256, 12);
  auto prepared = PlacementTexture::create(texture);
  ASSERT_TRUE(prepared.ok()) << prepared.error().message;
  const PlacementTexture& pt = prepared.value();
  EXPECT_EQ(pt.level_count(), 9u);  // 256 .. 1
  EXPECT_EQ(pt.level(8).width, 1);
  const PlacementTextureLevel l1 = pt.level(1);
  EXPECT_EQ(l1.width, 128);
  const double mean = (double(texture.at(6, 10)) + texture.at(7, 10) + (double(texture.at(6, 11)) + texture.at(7, 11)));
  EXPECT_EQ(l1.samples[5 * 128 + 3], static_cast<float>(0.25 * mean));
  const PlacementTemplate t = cut_out(texture, 90, 31, 50, 40, 0.3, 0.05, 22);
  for (const double tolerance : {0.0, 0.5, 1e9}) {
    PlacementOptions o{.tolerance = tolerance};
    o.max_exhaustive_work = std::uint64_t{1} << 18;
    QuiltRng a = QuiltRng::for_stream(9, 1);
    QuiltRng b = QuiltRng::for_stream(9, 1);
    const auto direct = find_placement(texture, t, o, a);
    const auto reused = find_placement(pt, t, o, b);
    ASSERT_TRUE(direct.ok() && reused.ok());
    EXPECT_EQ(direct.value().offset_x, reused.value().offset_x);
    EXPECT_EQ(direct.value().offset_y, reused.value().offset_y);
    EXPECT_EQ(direct.value().error, reused.value().error);
    EXPECT_EQ(direct.value().evaluated_offsets, reused.value().evaluated_offsets);
    EXPECT_EQ(direct.value().levels, 3);
  }
  HeightMap odd = HeightMap::create(50, 7, 0.05).value();
  EXPECT_EQ(PlacementTexture::create(odd).value().level_count(), 3u);  // 50x7, 25x3, 12x1
  odd.at(49, 6) = std::numeric_limits<float>::infinity();
  const auto refused = PlacementTexture::create(odd);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("(49, 6)"), std::string::npos) << refused.error().message;
}

void expect_refused(const HeightMap& texture, const PlacementTemplate& t, const PlacementOptions& o,
                    const char* what);

// ---- On the torus (a tileable texture: the procedural leather repeats with the image) ----

PlacementOptions on_torus(double tolerance, std::int32_t max_levels = 16) {
  PlacementOptions o;
  o.tolerance = tolerance;
  o.max_levels = max_levels;
  o.max_exhaustive_work = std::uint64_t{1} << 18;  // coarse levels even for these small textures
  if (max_levels == 1) o.max_coarse_work = ~std::uint64_t{0};  // every offset
  o.wrap = true;
  return o;
}

TEST(PlacementTorus, FindsACutOutThatStraddlesTheTexturesEdges) {
  const HeightMap texture = leather(256, 21);
  // At (230, 240) a 64 x 48 template runs over the right and the bottom edge: off the torus no offset holds it.
  const PlacementTemplate t = cut_out(texture, 230, 240, 64, 48, 0.25, 0.0, 31);
  for (const std::int32_t max_levels : {1, 16}) {
    const Placement p = place(texture, t, on_torus(0.0, max_levels), 1);
    EXPECT_EQ(p.offset_x, 230) << max_levels;
    EXPECT_EQ(p.offset_y, 240) << max_levels;
    EXPECT_LT(p.error, 1e-12);
    EXPECT_EQ(p.levels, max_levels == 1 ? 1 : 3);
    if (max_levels == 1) {
      EXPECT_EQ(p.evaluated_offsets, 256u * 256u);  // every offset of the torus
    }
  }
}

// The lattice on the torus (its own row-by-row error sums): a small template cut out across the texture's corner is
// found through a lattice whose offsets wrap, among the best offsets of the whole torus.
TEST(PlacementTorus, ASmallTemplateSearchesAWrappingLatticeAndFindsAnOffsetAmongTheBest) {
  const HeightMap texture = leather(256, 24);
  const PlacementTemplate t = cut_out(texture, 247, 250, 16, 16, 1.0, 0.02, 34);
  PlacementOptions o = on_torus(0.0, 1);  // the lattice on the texture itself
  o.max_coarse_work = std::uint64_t{1} << 14;
  const Placement p = place(texture, t, o, 4);
  EXPECT_EQ(p.levels, 1);
  EXPECT_LT(p.evaluated_offsets, 4000u);
  std::vector<double> all;
  for (std::int32_t y = 0; y < texture.height(); ++y) {
    for (std::int32_t x = 0; x < texture.width(); ++x) all.push_back(placement_error(texture, t, x, y, true));
  }
  std::sort(all.begin(), all.end());
  EXPECT_LE(p.error, all[all.size() / 200]) << "within the best 0.5 % of " << all.size() << " offsets";
  EXPECT_EQ(p.error, placement_error(texture, t, p.offset_x, p.offset_y, true));
}

TEST(PlacementTorus, ATemplateLargerThanTheTextureAddsItsWrappedPixels) {
  const HeightMap texture = leather(64, 22);
  const PlacementTemplate t = cut_out(texture, 20, 50, 150, 90, 0.2, 0.02, 32);
  for (const std::int32_t max_levels : {1, 16}) {
    const Placement p = place(texture, t, on_torus(0.0, max_levels), 2);
    EXPECT_EQ(p.offset_x, 20) << max_levels;
    EXPECT_EQ(p.offset_y, 50) << max_levels;
    EXPECT_NEAR(p.error, brute_force_error(texture, t, 20, 50), 1e-12);
  }
  expect_refused(texture, t, PlacementOptions{}, "larger than the texture off the torus");
}

TEST(PlacementTorus, ErrorAgreesBitForBitWithPlacementErrorAndBruteForce) {
  const HeightMap texture = leather(96, 23);
  const PlacementTemplate t = cut_out(texture, 70, 5, 41, 37, 0.4, 0.1, 33);
  for (const std::uint64_t seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    for (const std::int32_t max_levels : {1, 16}) {
      const Placement p = place(texture, t, on_torus(1e9, max_levels), seed);  // a spread of offsets
      ASSERT_GE(p.offset_x, 0);
      ASSERT_LT(p.offset_x, 96);
      ASSERT_GE(p.offset_y, 0);
      ASSERT_LT(p.offset_y, 96);
      EXPECT_EQ(p.error, placement_error(texture, t, p.offset_x, p.offset_y, true)) << seed;
      EXPECT_NEAR(p.error, brute_force_error(texture, t, p.offset_x, p.offset_y), 1e-12) << seed;
    }
  }
  // Off the torus the wrapping form agrees with the plain one wherever the template lies inside the texture.
  EXPECT_EQ(placement_error(texture, t, 10, 20, true), placement_error(texture, t, 10, 20));
}

TEST(PlacementTorus, SameResultAtOneAndTwoThreads) {
  const HeightMap texture = leather(128, 24);
  const PlacementTemplate t = cut_out(texture, 100, 90, 70, 60, 0.2, 0.1, 34);
  for (const double tolerance : {0.0, 0.3, 1e9}) {
    Placement one, two;
    tbb::task_arena(1).execute([&] { one = place(texture, t, on_torus(tolerance), 5); });
    tbb::task_arena(2).execute([&] { two = place(texture, t, on_torus(tolerance), 5); });
    EXPECT_EQ(one.offset_x, two.offset_x);
    EXPECT_EQ(one.offset_y, two.offset_y);
    EXPECT_EQ(one.error, two.error);
    EXPECT_EQ(one.candidate_count, two.candidate_count);
    EXPECT_EQ(one.evaluated_offsets, two.evaluated_offsets);
    EXPECT_GT(one.levels, 1);
  }
}

TEST(PlacementTorus, CoarseLevelsOnlyWhileTheTextureSidesAreEven) {
  // 100 -> 50 -> 25: a third halving of an odd side would not repeat with half the period.
  const HeightMap texture = leather(100, 25);
  const PlacementTemplate t = cut_out(texture, 90, 3, 80, 80, 0.5, 0.0, 35);
  PlacementOptions o = on_torus(0.0);
  o.max_exhaustive_work = 1;
  o.min_coarse_side_px = 1;
  const Placement p = place(texture, t, o, 3);
  EXPECT_EQ(p.levels, 3);
  EXPECT_EQ(p.offset_x, 90);
  EXPECT_EQ(p.offset_y, 3);
  o.wrap = false;
  QuiltRng rng(1);
  EXPECT_GT(find_placement(texture, cut_out(texture, 0, 0, 80, 80, 0.5, 0.0, 35), o, rng).value().levels, 3)
      << "off the torus odd sides do not stop the halving (the halved template must fit the halved texture)";
}

void expect_refused(const HeightMap& texture, const PlacementTemplate& t, const PlacementOptions& o,
                    const char* what) {
  QuiltRng rng(1);
  const auto r = find_placement(texture, t, o, rng);
  ASSERT_FALSE(r.ok()) << what;
  EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument) << what;
  EXPECT_NE(r.error().message.find("placement"), std::string::npos) << r.error().message;
}

TEST(Placement, RefusesInvalidInputs) {
  const HeightMap texture = leather(32, 11);
  const PlacementTemplate good = cut_out(texture, 2, 3, 8, 6, 0.5, 0.0, 20);
  const PlacementOptions o;
  expect_refused(HeightMap{}, good, o, "empty texture");
  expect_refused(texture, PlacementTemplate{}, o, "empty template");
  expect_refused(texture, cut_out(leather(40, 1), 0, 0, 33, 8, 0.5, 0.0, 1), o, "wider than the texture");
  PlacementTemplate t = good;
  t.weight.pop_back();
  expect_refused(texture, t, o, "short weights");
  t = good;
  t.weighted_value.push_back(0.0);
  expect_refused(texture, t, o, "long weighted values");
  t = good;
  std::fill(t.weight.begin(), t.weight.end(), 0.0);
  std::fill(t.weighted_value.begin(), t.weighted_value.end(), 0.0);
  expect_refused(texture, t, o, "no weight");
  t = good;
  t.weight[5] = -1.0;
  expect_refused(texture, t, o, "negative weight");
  t = good;
  t.weight[7] = std::numeric_limits<double>::quiet_NaN();
  expect_refused(texture, t, o, "NaN weight");
  t = good;
  t.weighted_value[9] = std::numeric_limits<double>::infinity();
  expect_refused(texture, t, o, "infinite weighted value");
  t = good;
  t.weight[11] = 0.0;
  t.weighted_value[11] = 1.0;
  expect_refused(texture, t, o, "weighted value without weight");
  HeightMap nan_texture = texture;
  nan_texture.at(30, 31) = std::numeric_limits<float>::quiet_NaN();
  expect_refused(nan_texture, good, o, "NaN texture sample");
  expect_refused(texture, good, PlacementOptions{.tolerance = -0.1}, "negative tolerance");
  expect_refused(texture, good, PlacementOptions{.tolerance = std::nan("")}, "NaN tolerance");
  expect_refused(texture, good, PlacementOptions{.min_candidates = 0}, "no candidates");
  expect_refused(texture, good, PlacementOptions{.min_candidates = 10, .max_candidates = 9}, "max below min");
  PlacementOptions no_levels;
  no_levels.max_levels = 0;
  expect_refused(texture, good, no_levels, "no levels");
}

}  // namespace
}  // namespace grain
