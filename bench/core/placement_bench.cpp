// The placement search of 3D quilting on a 1024² leather texture with ring-shaped sparse templates (an overlap band
// around a region): coarse to fine, exhaustive, and the huge-tolerance random placement.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <utility>

#include "grain/core/placement.hpp"
#include "grain/core/procedural_grain.hpp"
#include "grain/core/quilting.hpp"

namespace {

const grain::HeightMap& texture() {
  static const grain::HeightMap map =
      std::move(grain::make_procedural_grain({.kind = grain::ProceduralGrainKind::Leather, .size_px = 1024, .seed = 3}))
          .value();
  return map;
}

double unit(grain::quilting::QuiltRng& rng) { return static_cast<double>(rng.next() >> 11) * 0x1.0p-53; }

// A side x side template: a quarter of the pixels of the ring 0.32 side < r < 0.48 side around its centre (about
// 10 % of the square), heights of the texture at (x0, y0) plus uniform noise of +-0.05 (the texture read modulo its
// size: the leather tiles).
grain::PlacementTemplate ring_template(std::int32_t side, std::int32_t x0, std::int32_t y0) {
  grain::quilting::QuiltRng rng(side);
  const auto n = static_cast<std::size_t>(side) * static_cast<std::size_t>(side);
  grain::PlacementTemplate t{side, side, std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)};
  const double c = 0.5 * side;
  for (std::int32_t y = 0; y < side; ++y) {
    for (std::int32_t x = 0; x < side; ++x) {
      const double r = std::hypot(x + 0.5 - c, y + 0.5 - c);
      if (r < 0.32 * side || r > 0.48 * side || unit(rng) >= 0.25) continue;
      const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(side) + static_cast<std::size_t>(x);
      t.weight[i] = 0.5 + unit(rng);
      const float h = texture().at((x0 + x) % texture().width(), (y0 + y) % texture().height());  // tiles
      t.weighted_value[i] = t.weight[i] * (h + 0.1 * (unit(rng) - 0.5));
    }
  }
  return t;
}

const grain::PlacementTexture& prepared_texture() {
  static const grain::PlacementTexture prepared = std::move(grain::PlacementTexture::create(texture())).value();
  return prepared;
}

// Runs `search` once per iteration (a fresh seed each) and reports the last placement against the cut-out at
// (x0, y0) of template t: the counters both searches below give.
template <class Search>
void run_searches(benchmark::State& state, const grain::PlacementTemplate& t, std::int32_t x0, std::int32_t y0,
                  Search&& search) {
  grain::Placement p;
  std::uint64_t seed = 0;
  benchmark::DoNotOptimize(&prepared_texture());  // made before the clock runs: the first case would pay for it
  for (auto _ : state) {
    grain::quilting::QuiltRng rng = grain::quilting::QuiltRng::for_stream(1, seed++);
    auto r = search(rng);
    if (!r.ok()) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    p = r.value();
    benchmark::DoNotOptimize(p);
  }
  std::size_t nonzero = 0;
  for (const double w : t.weight) nonzero += w > 0.0 ? 1 : 0;
  state.counters["nonzero_px"] = static_cast<double>(nonzero);
  state.counters["levels"] = p.levels;
  state.counters["evaluated"] = static_cast<double>(p.evaluated_offsets);
  state.counters["candidates"] = static_cast<double>(p.candidate_count);
  state.counters["error"] = p.error;
  state.counters["best_error"] = p.best_error;
  state.counters["found_cut"] = p.offset_x == x0 && p.offset_y == y0 ? 1 : 0;  // last iteration
}

// Args: template side, max pyramid levels (1 = exhaustive), tolerance in thousandths (-1 = 1e9, random placement),
// prepared (1: a PlacementTexture built once, as the planner does; 0: the HeightMap form, checked and halved per call).
void BM_Placement_Find(benchmark::State& state) {
  const auto side = static_cast<std::int32_t>(state.range(0));
  const std::int32_t x0 = 301, y0 = 187;
  const grain::PlacementTemplate t = ring_template(side, x0, y0);
  grain::PlacementOptions options;
  options.max_levels = static_cast<std::int32_t>(state.range(1));
  if (options.max_levels == 1) options.max_coarse_work = ~std::uint64_t{0};  // the exhaustive baseline
  options.tolerance = state.range(2) < 0 ? 1e9 : static_cast<double>(state.range(2)) / 1000.0;
  run_searches(state, t, x0, y0, [&](grain::quilting::QuiltRng& rng) {
    return state.range(3) != 0 ? grain::find_placement(prepared_texture(), t, options, rng)
                               : grain::find_placement(texture(), t, options, rng);
  });
  const std::int64_t offsets = (1025 - side) * (1025 - side);
  state.SetItemsProcessed(state.iterations() * offsets);  // offsets covered by one search
}
BENCHMARK(BM_Placement_Find)
    ->ArgNames({"side", "levels", "tol_milli", "prepared"})
    ->Args({16, 16, 100, 1})
    ->Args({64, 16, 100, 1})
    ->Args({300, 16, 100, 1})
    ->Args({300, 16, 100, 0})
    ->Args({600, 16, 100, 1})
    ->Args({600, 16, 100, 0})
    ->Args({300, 16, 0, 1})
    ->Args({300, 16, -1, 1})
    ->Args({600, 16, -1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Placement_Find)
    ->ArgNames({"side", "levels", "tol_milli", "prepared"})
    ->Args({300, 1, 100, 1})
    ->Args({600, 1, 100, 1})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

// On the torus (PlacementOptions::wrap, the planner's search on its tileable texture): every offset of the texture,
// the template cut out across its corner (at 900, 850), up to larger than the texture. Args: template side,
// tolerance in thousandths (-1 = 1e9, random placement).
void BM_Placement_FindOnTorus(benchmark::State& state) {
  const auto side = static_cast<std::int32_t>(state.range(0));
  const std::int32_t x0 = 900, y0 = 850;
  const grain::PlacementTemplate t = ring_template(side, x0, y0);
  grain::PlacementOptions options;
  options.tolerance = state.range(1) < 0 ? 1e9 : static_cast<double>(state.range(1)) / 1000.0;
  options.wrap = true;
  run_searches(state, t, x0, y0,
               [&](grain::quilting::QuiltRng& rng) { return grain::find_placement(prepared_texture(), t, options, rng); });
  state.SetItemsProcessed(state.iterations() * 1024 * 1024);
}
BENCHMARK(BM_Placement_FindOnTorus)
    ->ArgNames({"side", "tol_milli"})
    ->Args({16, 100})
    ->Args({64, 100})
    ->Args({300, 100})
    ->Args({600, 100})
    ->Args({1500, 100})
    ->Args({300, -1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
