#!/usr/bin/env bash
# Builds Release with benchmarks and runs every Google Benchmark binary, writing JSON results to out/bench/
# (or the folder given): scripts/bench.sh [OUT_DIR] [--benchmark_filter=REGEX ...]
# scripts/bench.sh e2e [OUT_DIR] [CASE ...]: the end-to-end table instead (scripts/bench_e2e.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [ "${1:-}" = e2e ]; then
  shift
  exec "$root/scripts/bench_e2e.sh" "$@"
fi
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
