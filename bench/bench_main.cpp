// The benchmarks' main: the allocator settings of the grain tool (so the figures are the tool's), then Google
// Benchmark's usual command line.
#include <benchmark/benchmark.h>

#include "grain/core/allocator.hpp"

int main(int argc, char** argv) {
  grain::set_up_process_allocator(argv);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
