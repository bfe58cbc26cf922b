#!/usr/bin/env bash
# Configures and builds grain in build/release (or the folder and options given): scripts/build.sh [DIR [CMAKE_ARGS...]]
# GRAIN_TARGET="NAME ..." builds only those targets (e.g. grain); GRAIN_JOBS sets the parallel jobs (default 2);
# GRAIN_SOURCE builds another CMake project (the package consumer) the same way.
# Compiles through ccache when it is installed, with its cache outside the clone (ccache's own default folder, or
# CCACHE_DIR), so a new clone of the same sources compiles from the cache: paths are hashed relative to the clone.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dir=${1:-$root/build/release}
shift || true
mkdir -p "$(dirname "$dir")"
launcher=()
if command -v ccache >/dev/null; then
  export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=true CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
cmake -S "${GRAIN_SOURCE:-$root}" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "$@" >"$dir.configure.log" 2>&1 ||
  { cat "$dir.configure.log"; exit 1; }
# shellcheck disable=SC2086 # GRAIN_TARGET is a space-separated list
cmake --build "$dir" -j"${GRAIN_JOBS:-2}" ${GRAIN_TARGET:+--target $GRAIN_TARGET}
