// The preview rasterizer on a 1M-triangle leather-like relief at 2000 px, drawn in streamed chunks as the tools will,
// and the resolve of its buffers into RGB.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "grain/core/preview.hpp"

namespace grain {
namespace {

constexpr int kCells = 707;              // 2 * 707^2 = 999 698 triangles
constexpr double kSideMm = 50.0;         // 0.071 mm cells: the grain's edge length
constexpr std::size_t kChunk = 65536;    // triangles a draw call, like a tile's chunk

// A kCells x kCells grid over [0, 50] mm^2 with 0.05 mm of relief at a 0.8 mm scale.
std::vector<Triangle> relief_grid() {
  std::vector<Triangle> out;
  out.reserve(2 * kCells * kCells);
  const auto corner = [](int i, int j) {
    const double x = kSideMm * i / kCells, y = kSideMm * j / kCells;
    const double z = 0.05 * std::sin(7.9 * x) * std::sin(8.3 * y) + 0.02 * std::sin(23.0 * x + 17.0 * y);
    return Vec3f{static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)};
  };
  for (int j = 0; j < kCells; ++j) {
    for (int i = 0; i < kCells; ++i) {
      out.push_back({{corner(i, j), corner(i + 1, j), corner(i + 1, j + 1)}});
      out.push_back({{corner(i, j), corner(i + 1, j + 1), corner(i, j + 1)}});
    }
  }
  return out;
}

std::vector<std::uint32_t> stripes_of_regions(const std::vector<Triangle>& mesh) {
  std::vector<std::uint32_t> regions;
  regions.reserve(mesh.size());
  for (const Triangle& t : mesh) regions.push_back(static_cast<std::uint32_t>(t.v[0].x / 10.0f));
  return regions;
}

PreviewOptions options_for(PreviewView view, bool overlay) {
  PreviewOptions options;
  options.width_px = 2000;
  options.view = view;
  options.overlay = overlay;
  return options;
}

/// create + draw of every triangle in chunks; items = triangles.
void draw_all(benchmark::State& state, PreviewView view, bool overlay) {
  const std::vector<Triangle> mesh = relief_grid();
  const std::vector<std::uint32_t> regions = stripes_of_regions(mesh);
  std::uint64_t drawn = 0;
  for (auto _ : state) {
    Result<PreviewRenderer> r = PreviewRenderer::create(options_for(view, overlay), {0, 0, -0.1}, {50, 50, 0.1});
    if (!r.ok()) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    for (std::size_t at = 0; at < mesh.size(); at += kChunk) {
      const std::size_t n = std::min(kChunk, mesh.size() - at);
      r.value().draw(std::span(mesh).subspan(at, n),
                     overlay ? std::span(regions).subspan(at, n) : std::span<const std::uint32_t>());
    }
    drawn += r.value().triangles_drawn();
    benchmark::DoNotOptimize(&r.value());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(drawn));
}

void BM_Preview_DrawEject(benchmark::State& state) { draw_all(state, PreviewView::Eject, false); }
BENCHMARK(BM_Preview_DrawEject)->Unit(benchmark::kMillisecond);

void BM_Preview_DrawIsoOverlay(benchmark::State& state) { draw_all(state, PreviewView::Iso, true); }
BENCHMARK(BM_Preview_DrawIsoOverlay)->Unit(benchmark::kMillisecond);

/// finish() of the drawn relief with overlay: items = pixels.
void BM_Preview_Finish(benchmark::State& state) {
  const std::vector<Triangle> mesh = relief_grid();
  Result<PreviewRenderer> r =
      PreviewRenderer::create(options_for(PreviewView::Eject, true), {0, 0, -0.1}, {50, 50, 0.1});
  if (!r.ok()) {
    state.SkipWithError(r.error().message.c_str());
    return;
  }
  r.value().draw(mesh, stripes_of_regions(mesh));
  std::int64_t pixels = 0;
  for (auto _ : state) {
    const RgbImage image = r.value().finish();
    pixels += static_cast<std::int64_t>(image.width) * image.height;
    benchmark::DoNotOptimize(image.rgb.data());
  }
  state.SetItemsProcessed(pixels);
}
BENCHMARK(BM_Preview_Finish)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace grain
