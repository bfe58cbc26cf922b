#!/usr/bin/env bash
# Configures and builds the sanitizer tree, build/sanitize: clang, AddressSanitizer + UndefinedBehaviorSanitizer,
# asserts on, holding both the test suite and the libFuzzer targets (the readers instrumented for coverage too).
# Used by scripts/test.sh and scripts/fuzz.sh; GRAIN_TARGET builds only some targets (scripts/build.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
# -g1 (line tables) keeps file:line in the sanitizers' reports and compiles a quarter faster than -g. Clang's
# precompiled headers record the absolute paths and times of the clone that made them, which defeats the compiler
# cache across clones: this tree goes without them.
CC=clang CXX=clang++ exec "$root/scripts/build.sh" "$root/build/sanitize" -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" -DGRAIN_SANITIZE=address,undefined -DGRAIN_BUILD_FUZZ=ON \
  -DGRAIN_BUILD_BENCH=OFF -DCMAKE_DISABLE_PRECOMPILE_HEADERS=ON
