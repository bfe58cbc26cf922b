#!/usr/bin/env bash
# Configures and builds grain in build/release (or the folder and options given): scripts/build.sh [DIR [CMAKE_ARGS...]]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dir=${1:-$root/build/release}
shift || true
cmake -S "$root" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >"$dir.configure.log" 2>&1 ||
  { mkdir -p "$dir"; cat "$dir.configure.log"; exit 1; }
cmake --build "$dir" -j"${GRAIN_JOBS:-2}"
