#!/usr/bin/env bash
# Configures and builds grain in build/release (or the folder and options given): scripts/build.sh [DIR [CMAKE_ARGS...]]
# GRAIN_TARGET="NAME ..." builds only those targets (e.g. grain); GRAIN_JOBS sets the parallel jobs (default 2).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dir=${1:-$root/build/release}
shift || true
cmake -S "$root" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >"$dir.configure.log" 2>&1 ||
  { mkdir -p "$dir"; cat "$dir.configure.log"; exit 1; }
# shellcheck disable=SC2086 # GRAIN_TARGET is a space-separated list
cmake --build "$dir" -j"${GRAIN_JOBS:-2}" ${GRAIN_TARGET:+--target $GRAIN_TARGET}
