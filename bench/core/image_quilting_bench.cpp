// 2D image quilting (grain synth): whole syntheses at the sizes of the issue, and one block's FFT search.
#include <benchmark/benchmark.h>

#include "../../core/src/overlap_search.hpp"
#include "grain/core/image_quilting.hpp"
#include "grain/core/procedural_grain.hpp"

namespace {

grain::HeightMap leather(std::int32_t size) {
  return std::move(grain::make_procedural_grain({.kind = grain::ProceduralGrainKind::Leather, .size_px = size, .seed = 3}))
      .value();
}

// Args: sample size, output size, block, mode (0 random, 1 overlap, 2 cut), tileable.
void BM_ImageQuilting_Synthesize(benchmark::State& state) {
  const grain::HeightMap sample = leather(static_cast<std::int32_t>(state.range(0)));
  grain::ImageQuiltingOptions options;
  options.width = options.height = static_cast<std::int32_t>(state.range(1));
  options.block_px = static_cast<std::int32_t>(state.range(2));
  options.overlap_px = options.block_px / 6;
  options.mode = static_cast<grain::QuiltMode>(state.range(3));
  options.tileable = state.range(4) != 0;
  double seam_rms = 0.0;
  for (auto _ : state) {
    auto result = grain::quilt_image(sample, options);
    if (!result.ok()) {
      state.SkipWithError(result.error().message.c_str());
      return;
    }
    seam_rms = result.value().stats.seams.seam_rms;
    benchmark::DoNotOptimize(result.value().map.samples().data());
  }
  state.counters["seam_rms"] = seam_rms;
  state.SetItemsProcessed(state.iterations() * options.width * options.height);
}
BENCHMARK(BM_ImageQuilting_Synthesize)
    ->ArgNames({"sample", "out", "block", "mode", "tileable"})
    ->Args({192, 384, 64, 0, 0})
    ->Args({192, 384, 64, 1, 0})
    ->Args({192, 384, 64, 2, 0})
    ->Args({192, 384, 64, 2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ImageQuilting_Synthesize)
    ->ArgNames({"sample", "out", "block", "mode", "tileable"})
    ->Args({512, 4096, 64, 2, 0})
    ->Args({512, 4096, 128, 2, 0})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

// One block's search over every window of a sample (L-shaped overlap): the FFT correlation and the refinement.
void BM_OverlapSearch_Block(benchmark::State& state) {
  const grain::HeightMap sample = leather(static_cast<std::int32_t>(state.range(0)));
  const auto block = static_cast<std::int32_t>(state.range(1));
  grain::detail::OverlapSearch search(sample, block);
  const grain::detail::OverlapShape shape{block / 6, block / 6, 0, 0};
  search.prepare(std::span(&shape, 1));
  std::vector<double> target;
  search.window(3, 5, target);
  std::vector<double> errors;
  for (auto _ : state) {
    search.search(target, shape, 0.1, errors);
    benchmark::DoNotOptimize(errors.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(search.position_count()));
}
BENCHMARK(BM_OverlapSearch_Block)->Args({192, 64})->Args({512, 64})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
