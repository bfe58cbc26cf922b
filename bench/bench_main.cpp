// The benchmarks' main: the allocator settings of the grain tool (so the figures are the tool's), then Google
// Benchmark's usual command line.
#include <benchmark/benchmark.h>

#include "grain/core/allocator.hpp"

int main(int argc, char** argv) {
  grain::restart_with_huge_pages(argv);
  grain::keep_freed_memory_for_reuse();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
