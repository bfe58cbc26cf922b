#!/usr/bin/env bash
# The test command: installs what the build needs, builds Release and runs every test, then the same suite under
# AddressSanitizer + UndefinedBehaviorSanitizer, then builds the fuzz targets with clang and runs each briefly.
# Environment: GRAIN_FUZZ_SECONDS (default 8) per fuzz target; GRAIN_SKIP_SANITIZE=1 / GRAIN_SKIP_FUZZ=1 to skip.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
mkdir -p build

"$root/scripts/setup.sh"

echo "== Release build and tests"
"$root/scripts/build.sh" build/release
ctest --test-dir build/release --output-on-failure -j2

if [ "${GRAIN_SKIP_SANITIZE:-0}" != 1 ]; then
  echo "== AddressSanitizer + UndefinedBehaviorSanitizer build and tests"
  # -g1 (line tables) keeps file:line in the sanitizers' reports and compiles a quarter faster than -g.
  "$root/scripts/build.sh" build/asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" \
    -DGRAIN_SANITIZE=address,undefined -DGRAIN_BUILD_BENCH=OFF
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build/asan --output-on-failure -j2
fi

if [ "${GRAIN_SKIP_FUZZ:-0}" != 1 ]; then
  echo "== Fuzz targets (clang, libFuzzer)"
  "$root/scripts/fuzz.sh" "${GRAIN_FUZZ_SECONDS:-8}"
fi
echo "== all tests passed"
