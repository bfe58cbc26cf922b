#!/usr/bin/env bash
# Builds Release with benchmarks and runs every Google Benchmark binary, writing JSON results to out/bench/
# (or the folder given): scripts/bench.sh [OUT_DIR] [--benchmark_filter=REGEX ...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out/bench}
shift || true
mkdir -p "$root/build" "$out"
"$root/scripts/setup.sh"
"$root/scripts/build.sh" "$root/build/release" -DGRAIN_BUILD_BENCH=ON
for exe in "$root"/build/release/bench/*_bench; do
  [ -x "$exe" ] || continue
  name=$(basename "$exe")
  echo "== $name"
  "$exe" --benchmark_out="$out/$name.json" --benchmark_out_format=json "$@"
done
echo "results in $out"
