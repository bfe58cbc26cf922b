#!/usr/bin/env bash
# The demo: installs what the build needs, builds grain, makes the built-in demo part and grain, and runs the main job
# on them. Outputs go to out/demo/ (or the folder given): scripts/demo.sh [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out/demo}
mkdir -p "$root/build" "$out"

"$root/scripts/setup.sh"
GRAIN_TARGET=grain "$root/scripts/build.sh" "$root/build/release"
grain=$root/build/release/tools/grain

echo "== demo inputs"
"$grain" gen part --shape panel --edge 0.1 -o "$out/panel.stl"
"$grain" gen texture --kind leather --size 2048 --pitch 0.05 --seed 1 -o "$out/leather.exr"
"$grain" inspect "$out/panel.stl"
"$grain" inspect "$out/leather.exr"

echo
echo "demo inputs are in $out: panel.stl (the demo part) and leather.exr (the demo grain, 0.05 mm/px)."
echo "The main job (grain run: ingest, quilting plan, displacement) is not built yet; the demo stops after the inputs."
