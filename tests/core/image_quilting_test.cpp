// 2D image quilting on the built-in grains: the three modes' seam order, tileable wrap, determinism, the FFT search.
#include "grain/core/image_quilting.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "../../core/src/overlap_search.hpp"
#include "grain/core/procedural_grain.hpp"
#include "grain/core/quilting.hpp"

namespace grain {
namespace {

HeightMap grain_sample(ProceduralGrainKind kind, std::int32_t size, std::uint64_t seed) {
  auto map = make_procedural_grain(
      {.kind = kind, .size_px = size, .pixel_pitch_mm = 0.05, .seed = seed, .cell_size_mm = 0.6});
  EXPECT_TRUE(map.ok());
  return std::move(map).value();
}

ImageQuiltingOptions small_options(QuiltMode mode) {
  ImageQuiltingOptions o;
  o.width = 150;
  o.height = 130;
  o.block_px = 24;
  o.overlap_px = 5;
  o.mode = mode;
  o.seed = 3;
  return o;
}

ImageQuiltingResult quilt(const HeightMap& sample, const ImageQuiltingOptions& o) {
  auto r = quilt_image(sample, o);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

std::vector<float> bytes_at_threads(const HeightMap& sample, const ImageQuiltingOptions& o, std::size_t threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const auto r = quilt(sample, o);
  return {r.map.samples().begin(), r.map.samples().end()};
}

class QuiltModes : public ::testing::TestWithParam<ProceduralGrainKind> {};

TEST_P(QuiltModes, SeamJumpShrinksFromRandomToOverlapToCut) {
  const HeightMap sample = grain_sample(GetParam(), 96, 5);
  const auto random = quilt(sample, small_options(QuiltMode::Random)).stats;
  const auto overlap = quilt(sample, small_options(QuiltMode::Overlap)).stats;
  const auto cut = quilt(sample, small_options(QuiltMode::Cut)).stats;
  EXPECT_GT(random.seams.seam_rms, overlap.seams.seam_rms);
  EXPECT_GT(overlap.seams.seam_rms, cut.seams.seam_rms);
  // The matched modes choose blocks that fit the overlap far better than chance.
  EXPECT_LT(overlap.mean_overlap_error, 0.5 * random.mean_overlap_error);
  EXPECT_GE(cut.mean_candidates, 1.0);
}

INSTANTIATE_TEST_SUITE_P(BuiltInGrains, QuiltModes,
                         ::testing::Values(ProceduralGrainKind::Leather, ProceduralGrainKind::Cells),
                         [](const auto& kind) { return std::string(procedural_grain_kind_name(kind.param)); });

TEST(QuiltImage, DoesNotCopyTheSampleVerbatimWhenItIsLargerThanTheOutput) {
  // Each block's exact continuation of its neighbour matches with error 0; were it allowed, a sample larger than
  // the output would be copied whole, and the overlap and cut modes would give the same seamless copy.
  const HeightMap sample = grain_sample(ProceduralGrainKind::Leather, 160, 7);
  ImageQuiltingOptions o = small_options(QuiltMode::Overlap);
  o.width = 80;
  o.height = 80;
  const auto overlap = quilt(sample, o).stats;
  o.mode = QuiltMode::Cut;
  const auto cut = quilt(sample, o).stats;
  EXPECT_GT(overlap.mean_overlap_error, 0.0);
  EXPECT_GT(overlap.seams.seam_rms, cut.seams.seam_rms);
}

TEST(QuiltImage, CoarseToFineSearchFindsBlocksAsGoodAsTheExhaustiveOne) {
  // A 300 px sample is searched coarse to fine by default (one halving); the blocks it finds fit about as well.
  const HeightMap sample = grain_sample(ProceduralGrainKind::Leather, 300, 12);
  ImageQuiltingOptions o = small_options(QuiltMode::Cut);
  o.block_px = 32;
  o.overlap_px = 6;
  o.width = 84;
  o.height = 84;
  const auto pyramid = quilt(sample, o);
  o.exhaustive_search = true;
  const auto exhaustive = quilt(sample, o);
  EXPECT_LT(pyramid.stats.mean_overlap_error, 1.5 * exhaustive.stats.mean_overlap_error);
  EXPECT_LT(pyramid.stats.seams.seam_rms, 1.25 * exhaustive.stats.seams.seam_rms);
  o.exhaustive_search = false;
  o.mode = QuiltMode::Random;
  EXPECT_GT(quilt(sample, o).stats.seams.seam_rms, pyramid.stats.seams.seam_rms);
  o.mode = QuiltMode::Cut;
  const std::vector<float> one = bytes_at_threads(sample, o, 1);
  EXPECT_TRUE(std::equal(one.begin(), one.end(), pyramid.map.samples().begin()));
}

TEST(QuiltImage, OutputHasTheRequestedSizeThePitchAndTheSampleRange) {
  const HeightMap sample = grain_sample(ProceduralGrainKind::Leather, 64, 2);
  for (const QuiltMode mode : {QuiltMode::Random, QuiltMode::Overlap, QuiltMode::Cut}) {
    ImageQuiltingOptions o = small_options(mode);
    o.blend_px = mode == QuiltMode::Cut ? 2.0 : 0.0;
    const auto r = quilt(sample, o);
    EXPECT_EQ(r.map.width(), 150);
    EXPECT_EQ(r.map.height(), 130);
    EXPECT_EQ(r.map.pixel_pitch_mm(), sample.pixel_pitch_mm());
    EXPECT_GE(r.map.min(), sample.min());
    EXPECT_LE(r.map.max(), sample.max());
    EXPECT_EQ(r.stats.blocks_x, 8);  // 1 + ceil((150 - 24) / 19)
    EXPECT_EQ(r.stats.blocks_y, 7);  // 1 + ceil((130 - 24) / 19)
  }
}

TEST(QuiltImage, EveryOutputPixelComesFromTheSampleWithoutBlending) {
  // Without blending each value is copied: it must occur in the sample.
  const HeightMap sample = grain_sample(ProceduralGrainKind::Cells, 48, 9);
  std::vector<float> values(sample.samples().begin(), sample.samples().end());
  std::sort(values.begin(), values.end());
  const auto r = quilt(sample, small_options(QuiltMode::Cut));
  for (const float v : r.map.samples()) ASSERT_TRUE(std::binary_search(values.begin(), values.end(), v));
}

TEST(QuiltImage, SameBitsAtOneAndTwoThreads) {
  const HeightMap sample = grain_sample(ProceduralGrainKind::Leather, 80, 4);
  for (const bool tileable : {false, true}) {
    ImageQuiltingOptions o = small_options(QuiltMode::Cut);
    o.tileable = tileable;
    o.width = 152;  // a multiple of the step 19 for tileable
    o.height = 114;
    o.blend_px = 1.5;
    const std::vector<float> one = bytes_at_threads(sample, o, 1);
    const std::vector<float> two = bytes_at_threads(sample, o, 2);
    ASSERT_EQ(one.size(), two.size());
    EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(float)), 0) << "tileable " << tileable;
  }
}

TEST(QuiltImage, SeedChangesTheResult) {
  const HeightMap sample = grain_sample(ProceduralGrainKind::Leather, 64, 4);
  ImageQuiltingOptions a = small_options(QuiltMode::Cut);
  ImageQuiltingOptions b = a;
  b.seed = a.seed + 1;
  const auto ra = quilt(sample, a);
  const auto rb = quilt(sample, b);
  EXPECT_FALSE(std::equal(ra.map.samples().begin(), ra.map.samples().end(), rb.map.samples().begin()));
}

TEST(QuiltImage, TileableOutputHasNoSeamAtTheWrap) {
  const HeightMap sample = grain_sample(ProceduralGrainKind::Leather, 96, 6);
  ImageQuiltingOptions o = small_options(QuiltMode::Cut);
  o.width = 152;
  o.height = 133;  // not a multiple of the step: blocks spread evenly
  o.tileable = true;
  const auto tiled = quilt(sample, o).stats.seams;
  o.tileable = false;
  const auto plain = quilt(sample, o).stats.seams;
  // Across the wrap the tileable map is no rougher than along any line inside it; the plain map is.
  EXPECT_LE(tiled.wrap_line_rms_max, tiled.line_rms_max);
  EXPECT_LE(tiled.wrap_rms, 1.25 * tiled.neighbour_rms);
  EXPECT_GT(plain.wrap_line_rms_max, 1.5 * plain.line_rms_max);
  EXPECT_GT(plain.wrap_rms, 2.0 * plain.neighbour_rms);
}

TEST(QuiltImage, RejectsBadOptions) {
  const HeightMap sample = grain_sample(ProceduralGrainKind::Cells, 40, 1);
  const auto code = [&](auto&& edit) {
    ImageQuiltingOptions o = small_options(QuiltMode::Cut);
    edit(o);
    auto r = quilt_image(sample, o);
    return r.ok() ? std::string("ok") : std::string(error_code_name(r.error().code)) + ": " + r.error().message;
  };
  EXPECT_NE(code([](auto& o) { o.overlap_px = 13; }).find("`overlap_px`"), std::string::npos);
  EXPECT_NE(code([](auto& o) { o.overlap_px = 0; }).find("`overlap_px`"), std::string::npos);
  EXPECT_NE(code([](auto& o) { o.block_px = 41; }).find("larger than the sample"), std::string::npos);
  EXPECT_NE(code([](auto& o) { o.width = 0; }).find("`width x height`"), std::string::npos);
  EXPECT_NE(code([](auto& o) { o.width = 10000; o.height = 10000; }).find("too_large"), std::string::npos);
  EXPECT_NE(code([](auto& o) { o.tolerance = -1.0; }).find("`tolerance`"), std::string::npos);
  EXPECT_NE(code([](auto& o) { o.tileable = true; o.width = 20; }).find("`tileable`"), std::string::npos);
  EXPECT_EQ(code([](auto& o) { o.tileable = true; o.width = 38; o.height = 38; }), "ok");
}

TEST(MeasureSeams, CountsPairsOwnedByDifferentBlocks) {
  auto map = HeightMap::create(3, 2, 0.0);
  ASSERT_TRUE(map.ok());
  // values      owners
  // 0 1 3       0 0 1
  // 0 1 5       0 0 1
  const float values[] = {0, 1, 3, 0, 1, 5};
  std::copy(std::begin(values), std::end(values), map.value().samples().begin());
  const std::vector<std::int32_t> owners{0, 0, 1, 0, 0, 1};
  const SeamStatistics s = measure_seams(map.value(), owners);
  EXPECT_EQ(s.seam_pairs, 2u);                        // (1,0)-(2,0) jump 2, (1,1)-(2,1) jump 4
  EXPECT_DOUBLE_EQ(s.seam_rms, std::sqrt(10.0));
  EXPECT_EQ(s.wrap_seam_pairs, 2u);                   // (2,y)-(0,y): 3 and 5
  EXPECT_DOUBLE_EQ(s.wrap_seam_rms, std::sqrt(17.0));
  EXPECT_DOUBLE_EQ(s.wrap_rms, std::sqrt((9.0 + 25.0 + 0.0 + 0.0 + 4.0) / 5.0));  // and the 3 column wraps
  EXPECT_DOUBLE_EQ(s.line_rms_max, std::sqrt(10.0));  // line x = 1: jumps 2 and 4
  EXPECT_DOUBLE_EQ(s.wrap_line_rms_max, std::sqrt(17.0));
}

TEST(OverlapSearch, FftErrorsAgreeWithDirectSums) {
  // 50 px: FFT 52 x 64 (the column transform skips the zero rows below the block); 37 px: 40 x 64.
  for (const std::int32_t size : {50, 37}) {
    const HeightMap sample = grain_sample(ProceduralGrainKind::Leather, size, 8);
    const std::int32_t block = 12;
    detail::OverlapSearch search(sample, block);
    const std::vector<detail::OverlapShape> shapes{{4, 0, 0, 0}, {0, 3, 0, 0}, {4, 3, 0, 0}, {4, 3, 2, 5}};
    search.prepare(shapes);
    quilting::QuiltRng rng(5);
    std::vector<double> target(static_cast<std::size_t>(block * block));
    for (double& t : target) t = static_cast<double>(rng.uniform_below(1000)) / 1000.0;
    for (const auto& shape : shapes) {
      std::vector<double> errors;
      search.search(target, shape, 0.1, errors);
      ASSERT_EQ(errors.size(), search.position_count());
      double worst = 0.0;
      for (std::int32_t v = 0; v < search.positions_y(); ++v) {
        for (std::int32_t u = 0; u < search.positions_x(); ++u) {
          const double exact = search.exact_ssd(target, shape, u, v);
          worst = std::max(worst, std::abs(errors[static_cast<std::size_t>(v * search.positions_x() + u)] - exact));
        }
      }
      EXPECT_LT(worst, 1e-9) << size << " px";
    }
  }
}

TEST(OverlapSearch, ExactSsdStopsEarlyOnlyAboveTheBound) {
  const HeightMap sample = grain_sample(ProceduralGrainKind::Cells, 40, 3);
  const std::int32_t block = 16;
  const detail::OverlapSearch search(sample, block);
  const detail::OverlapShape shape{3, 3, 0, 0};
  std::vector<double> target;
  search.window(1, 2, target);
  for (std::int32_t v = 0; v < search.positions_y(); v += 5) {
    for (std::int32_t u = 0; u < search.positions_x(); u += 5) {
      const double whole = search.exact_ssd(target, shape, u, v);
      EXPECT_EQ(search.exact_ssd(target, shape, u, v, whole), whole);  // not above: the whole sum, bit for bit
      const double partial = search.exact_ssd(target, shape, u, v, 0.1 * whole);
      EXPECT_GT(partial, 0.1 * whole);
      EXPECT_LE(partial, whole);
    }
  }
  EXPECT_EQ(search.exact_ssd(target, shape, 1, 2), 0.0);
}

}  // namespace
}  // namespace grain
