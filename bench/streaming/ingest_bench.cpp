// Whole-ingest speed on a demo panel written as binary STL (warm page cache): triangles per second through scan,
// partition, distribute, weld and encode, with the tile bytes per triangle beside it.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "grain/core/demo_parts.hpp"
#include "grain/io/stl_writer.hpp"
#include "grain/streaming/ingest.hpp"

namespace grain::streaming {
namespace {

std::filesystem::path bench_dir() {
  return std::filesystem::temp_directory_path() / ("grain-ingest-bench-" + std::to_string(::getpid()));
}

// The panel at `edge_mm`, written once per process.
std::filesystem::path panel_file(double edge_mm) {
  const auto path = bench_dir() / ("panel-" + std::to_string(edge_mm) + ".stl");
  if (std::filesystem::exists(path)) return path;
  std::filesystem::create_directories(path.parent_path());
  auto generator = DemoPartGenerator::create({.shape = DemoShape::Panel, .edge_length_mm = edge_mm});
  auto writer = io::StlWriter::create(path);
  if (!generator.ok() || !writer.ok()) return {};
  std::vector<Triangle> chunk(1 << 14);
  while (const std::size_t n = generator.value().generate(chunk)) {
    if (!writer.value().write(std::span(chunk).first(n)).ok()) return {};
  }
  return writer.value().finish().ok() ? path : std::filesystem::path{};
}

void BM_Ingest_Panel(benchmark::State& state) {
  const double edge_mm = static_cast<double>(state.range(0)) / 1000.0;
  const auto input = panel_file(edge_mm);
  if (input.empty()) {
    state.SkipWithError("cannot write the panel");
    return;
  }
  std::uint64_t triangles = 0, bytes = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const auto work = bench_dir() / "work";
    std::filesystem::remove_all(work);
    state.ResumeTiming();
    IngestOptions options;
    options.input = input;
    options.work_dir = work;
    options.memory_budget_bytes = std::uint64_t{512} << 20;
    auto report = ingest_mesh(options);
    if (!report.ok()) {
      state.SkipWithError(report.error().message.c_str());
      return;
    }
    triangles = report.value().manifest.counts.triangles;
    bytes = 0;
    for (const TileRecord& t : report.value().manifest.tiles) bytes += t.bytes;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(triangles) * state.iterations());
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["tile_bytes_per_triangle"] = triangles ? double(bytes) / double(triangles) : 0.0;
  std::filesystem::remove_all(bench_dir());
}
BENCHMARK(BM_Ingest_Panel)->Arg(200)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace grain::streaming
