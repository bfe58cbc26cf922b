#!/usr/bin/env bash
# The test command: installs what the build needs; builds Release and runs every test; installs the package and
# builds and runs an out-of-tree consumer against it; builds one clang tree with AddressSanitizer +
# UndefinedBehaviorSanitizer that holds both the test suite and the libFuzzer targets, runs the suite in it, then
# runs each fuzz target briefly. Compiles through ccache (scripts/build.sh), so a second clone builds from the cache.
# Environment: GRAIN_FUZZ_SECONDS (default 8) per fuzz target; GRAIN_SKIP_SANITIZE=1 / GRAIN_SKIP_FUZZ=1 to skip.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
mkdir -p build
start=$SECONDS
lap() { echo "== $1 ($((SECONDS - start)) s so far)"; }

# The build's GRAIN_ASSERTS setting, as its grain --version reports it, must be the one expected.
expect_asserts() {
  "$1/tools/grain" --version | grep -q "(asserts $2)" ||
    { echo "test: $1 should be built with asserts $2: $("$1/tools/grain" --version)"; exit 1; }
}

"$root/scripts/setup.sh"
command -v ccache >/dev/null && ccache --zero-stats >/dev/null

lap "Release build and tests"
"$root/scripts/build.sh" build/release
ctest --test-dir build/release --output-on-failure -j2
expect_asserts build/release off

lap "Installed package and an out-of-tree consumer"
rm -rf build/install build/consumer
cmake --install build/release --prefix build/install >build/install.log
GRAIN_SOURCE="$root/tests/consumer" "$root/scripts/build.sh" build/consumer -DCMAKE_PREFIX_PATH="$root/build/install"
build/consumer/grain_consumer build/consumer/scratch

if [ "${GRAIN_SKIP_SANITIZE:-0}" != 1 ]; then
  lap "clang AddressSanitizer + UndefinedBehaviorSanitizer build (tests and fuzz targets) and tests"
  "$root/scripts/build-sanitize.sh"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build/sanitize --output-on-failure -j2
  expect_asserts build/sanitize on
  if [ "${GRAIN_SKIP_FUZZ:-0}" != 1 ]; then
    lap "Fuzz targets (libFuzzer, from the sanitizer tree)"
    "$root/scripts/fuzz.sh" "${GRAIN_FUZZ_SECONDS:-8}"
  fi
fi
command -v ccache >/dev/null && { ccache --show-stats | grep -Ei "^ *(hits|misses):" || true; }
lap "all tests passed"
