// Benchmarks of height-map sampling (the inner loop of displacement) and of height-map image decoding.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

#include "grain/core/height_map.hpp"
#include "grain/core/procedural_grain.hpp"
#include "grain/io/height_map_io.hpp"

namespace {

const grain::HeightMap& leather_1024() {
  static const grain::HeightMap map = [] {
    grain::ProceduralGrainOptions o;
    o.size_px = 1024;
    return grain::make_procedural_grain(o).value();
  }();
  return map;
}

// Positions in pixels, some outside the map so that the wrap/clamp paths run too: either uniformly random (cache
// misses dominate) or along a slanted line with sub-pixel steps (like displacing neighbouring mesh vertices).
std::vector<double> positions(std::size_t count, bool coherent) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> d(-200.0, 1224.0);
  std::vector<double> xy(2 * count);
  for (std::size_t i = 0; i < count; ++i) {
    xy[2 * i] = coherent ? -100.0 + 0.37 * static_cast<double>(i) : d(rng);
    xy[2 * i + 1] = coherent ? 50.0 + 0.011 * static_cast<double>(i) : d(rng);
  }
  return xy;
}

template <bool kBicubic, bool kCoherent = false>
void sample(benchmark::State& state, grain::Wrap wrap) {
  const grain::HeightMap& map = leather_1024();
  const std::vector<double> xy = positions(1 << 16, kCoherent);
  float sum = 0.0f;
  for (auto _ : state) {
    for (std::size_t i = 0; i < xy.size(); i += 2) {
      sum += kBicubic ? map.sample_bicubic_px(xy[i], xy[i + 1], wrap) : map.sample_bilinear_px(xy[i], xy[i + 1], wrap);
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(xy.size() / 2));
}

void BM_HeightMap_SampleBilinearRepeat(benchmark::State& state) { sample<false>(state, grain::Wrap::Repeat); }
void BM_HeightMap_SampleBilinearClamp(benchmark::State& state) { sample<false>(state, grain::Wrap::Clamp); }
void BM_HeightMap_SampleBicubicRepeat(benchmark::State& state) { sample<true>(state, grain::Wrap::Repeat); }
void BM_HeightMap_SampleBilinearRepeatCoherent(benchmark::State& state) { sample<false, true>(state, grain::Wrap::Repeat); }
BENCHMARK(BM_HeightMap_SampleBilinearRepeat);
BENCHMARK(BM_HeightMap_SampleBilinearRepeatCoherent);
BENCHMARK(BM_HeightMap_SampleBilinearClamp);
BENCHMARK(BM_HeightMap_SampleBicubicRepeat);

void BM_ProceduralGrain_Leather512(benchmark::State& state) {
  grain::ProceduralGrainOptions o;
  o.size_px = 512;
  for (auto _ : state) benchmark::DoNotOptimize(grain::make_procedural_grain(o).value().samples().data());
  state.SetItemsProcessed(state.iterations() * 512 * 512);
}
BENCHMARK(BM_ProceduralGrain_Leather512)->Unit(benchmark::kMillisecond);

// The bytes of the 1024^2 leather map written by grain's own writer.
std::vector<std::byte> encoded(bool exr) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / (exr ? "grain-bench-height.exr" : "grain-bench-height.png");
  const grain::Status written = exr ? grain::io::write_height_map_exr(path, leather_1024())
                                    : grain::io::write_height_map_png16(path, leather_1024(), 0.0f, 1.0f);
  if (!written.ok()) return {};
  std::ifstream in(path, std::ios::binary);
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::filesystem::remove(path);
  std::vector<std::byte> bytes(chars.size());
  for (std::size_t i = 0; i < chars.size(); ++i) bytes[i] = static_cast<std::byte>(chars[i]);
  return bytes;
}

void decode(benchmark::State& state, bool exr) {
  const std::vector<std::byte> bytes = encoded(exr);
  if (bytes.empty()) {
    state.SkipWithError("cannot encode the test image");
    return;
  }
  for (auto _ : state) {
    auto loaded = grain::io::read_height_map(std::span<const std::byte>(bytes), "bench");
    if (!loaded.ok()) {
      state.SkipWithError(loaded.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(loaded.value().map.samples().data());
  }
  state.SetItemsProcessed(state.iterations() * 1024 * 1024);
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes.size()));
}

void BM_HeightMapIo_DecodeExrFloat1024(benchmark::State& state) { decode(state, true); }
void BM_HeightMapIo_DecodePng16_1024(benchmark::State& state) { decode(state, false); }
BENCHMARK(BM_HeightMapIo_DecodeExrFloat1024)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HeightMapIo_DecodePng16_1024)->Unit(benchmark::kMillisecond);

}  // namespace
