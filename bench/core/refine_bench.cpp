// Refinement speed in output triangles per second, for a well-shaped triangle, a sliver and a coarse mesh.
#include <benchmark/benchmark.h>

#include <vector>

#include "grain/core/demo_parts.hpp"
#include "grain/core/refine.hpp"

namespace grain {
namespace {

void run(benchmark::State& state, const std::vector<Triangle>& inputs, double edge) {
  Result<TriangleRefiner> refiner = TriangleRefiner::create(RefineOptions{edge});
  if (!refiner.ok()) {
    state.SkipWithError(refiner.error().message.c_str());
    return;
  }
  std::vector<Triangle> out;
  std::uint64_t produced = 0;
  for (auto _ : state) {
    out.clear();
    for (const Triangle& t : inputs) {
      Result<std::size_t> n = refiner.value().refine(t, out);
      if (!n.ok()) {
        state.SkipWithError(n.error().message.c_str());
        return;
      }
    }
    produced += out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(produced));
  state.counters["output_triangles"] = static_cast<double>(out.size());
}

/// A 5 mm equilateral triangle refined to 0.05 mm (about 11 500 triangles).
void BM_Refine_Triangle(benchmark::State& state) {
  run(state, {Triangle{{Vec3f{0, 0, 0}, Vec3f{5, 0, 0}, Vec3f{2.5f, 4.3301270f, 0}}}}, 0.05);
}
BENCHMARK(BM_Refine_Triangle)->Unit(benchmark::kMillisecond);

/// A 10 mm x 0.05 mm sliver (CAD-export style) refined to 0.05 mm.
void BM_Refine_Sliver(benchmark::State& state) {
  run(state, {Triangle{{Vec3f{0, 0, 0}, Vec3f{10, 0, 0}, Vec3f{3, 0.05f, 0.01f}}}}, 0.05);
}
BENCHMARK(BM_Refine_Sliver)->Unit(benchmark::kMillisecond);

/// The demo box at 5 mm edges refined to 0.5 mm: many small inputs of about 10 E.
void BM_Refine_DemoBox(benchmark::State& state) {
  Result<DemoPartGenerator> generator = DemoPartGenerator::create(DemoPartOptions{DemoShape::Box, 5.0});
  std::vector<Triangle> inputs(generator.ok() ? generator.value().triangle_count() : 0);
  if (generator.ok()) generator.value().generate(inputs);
  run(state, inputs, 0.5);
}
BENCHMARK(BM_Refine_DemoBox)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace grain
