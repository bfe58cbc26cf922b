// Planar mesh quilting (Zhou 2006 §4) of each generated swatch kind over a 40 x 30 mm rectangle: elements per second,
// with the matching's quality (chosen against random mismatch) and the density beside it.
#include <benchmark/benchmark.h>

#include "grain/core/element_quilting.hpp"
#include "grain/core/swatch.hpp"

namespace grain {
namespace {

void BM_ElementQuilting_Plane(benchmark::State& state) {
  const auto kind = static_cast<SwatchKind>(state.range(0));
  auto swatch = make_swatch({.kind = kind, .pitch_mm = 2.0, .jitter = 0.25, .seed = 3});
  if (!swatch.ok()) {
    state.SkipWithError(swatch.error().message.c_str());
    return;
  }
  ElementQuiltingReport report;
  std::size_t elements = 0;
  for (auto _ : state) {
    auto result = quilt_elements(swatch.value(), {.size = {40, 30}, .seed = 1, .is_cancelled = {}});
    if (!result.ok()) {
      state.SkipWithError(result.error().message.c_str());
      return;
    }
    elements = result.value().elements.size();
    report = result.value().report;
    benchmark::DoNotOptimize(result.value().elements.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * elements));
  state.SetLabel(std::string(swatch_kind_name(kind)));
  state.counters["elements"] = static_cast<double>(elements);
  state.counters["chosen_over_random"] = report.chosen_mismatch_mean / report.random_mismatch_mean;
  state.counters["density_ratio"] = report.output_density_per_mm2 / report.swatch_density_per_mm2;
  state.counters["merged"] = static_cast<double>(report.merged);
}
BENCHMARK(BM_ElementQuilting_Plane)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace grain
