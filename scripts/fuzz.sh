#!/usr/bin/env bash
# Builds the libFuzzer targets in the sanitizer tree (clang, ASan + UBSan: scripts/build-sanitize.sh) and runs each
# for SECONDS (default 20), seeded with the malformed corpus the tests write, small generated parts and
# ../shared/data when present: scripts/fuzz.sh [SECONDS]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-20}
build=$root/build/sanitize
fuzz=$build/fuzz
targets="stl_reader_fuzz ply_reader_fuzz obj_reader_fuzz swatch_reader_fuzz image_reader_fuzz tile_reader_fuzz"
targets="$targets record_reader_fuzz x3p_reader_fuzz body_list_fuzz"
GRAIN_TARGET="$targets" "$root/scripts/build-sanitize.sh"

corpus=$fuzz/corpus
rm -rf "$corpus"
mkdir -p "$corpus"
# The test suite can write its malformed inputs as seeds (GRAIN_WRITE_CORPUS); use them when the Release tests exist.
for tests in io/grain_io_tests streaming/grain_tile_store_tests; do
  exe=$root/build/release/tests/$tests
  [ -x "$exe" ] && { GRAIN_WRITE_CORPUS="$corpus" "$exe" --gtest_filter='*Corpus*' >/dev/null || true; }
done
shared=$root/../shared/data
for target in stl ply obj swatch image tile record x3p body_list; do
  mkdir -p "$corpus/$target"
done
# A swatch is read from any PLY: the PLY seeds seed the swatch reader too.
cp -R "$corpus/ply/." "$corpus/swatch/"
# The records of a small planned (two grains), quilted and applied work folder seed the record reader (when the
# Release tool exists).
grain=$root/build/release/tools/grain
if [ -x "$grain" ]; then
  seed=$fuzz/record_seed
  rm -rf "$seed" && mkdir -p "$seed"
  if "$grain" gen part --shape octant --edge 2 -o "$seed/part.stl" >/dev/null &&
     "$grain" ingest "$seed/part.stl" --work "$seed/w" --memory 64M >/dev/null 2>&1 &&
     "$grain" gen texture --size 128 --pitch 0.5 --cell 3 -o "$seed/grain.png" >/dev/null &&
     "$grain" normals --work "$seed/w" --memory 64M >/dev/null 2>&1 &&
     "$grain" plan --work "$seed/w" --texture "$seed/grain.png" --pixel-size 0.5 --loops 5 --blend-loops 1 \
       --grain "draft-below:30=$seed/grain.png:0.5:0.05" --memory 64M >/dev/null 2>&1 &&
     "$grain" gen swatch --kind domes --pitch 5 -o "$seed/domes.ply" >/dev/null &&
     "$grain" elements --work "$seed/w" --swatch "$seed/domes.ply" --memory 64M >/dev/null 2>&1 &&
     "$grain" mask --work "$seed/w" --no-grain draft-below:20 --mask-fade 3 --memory 64M >/dev/null 2>&1 &&
     "$grain" apply --work "$seed/w" --elements --mask --memory 64M >/dev/null 2>&1; then
    for f in manifest.json tiles/normals.json tiles/regions.json tiles/plan.json tiles/applied/000000.json \
             tiles/elements.json tiles/elements/shapes.bin tiles/elements/000000.bin tiles/mask.json \
             tiles/mask/000000.bin; do
      cp "$seed/w/$f" "$corpus/record/$(basename "$f")"
    done
  fi
fi
if [ -d "$shared" ]; then
  find "$shared/meshes" -name '*.stl' -size -300k -exec cp {} "$corpus/stl/" \; 2>/dev/null || true
  find "$shared/meshes" -name '*.obj' -size -300k -exec cp {} "$corpus/obj/" \; 2>/dev/null || true
  find "$shared/textures" -type f -size -300k -exec cp {} "$corpus/image/" \; 2>/dev/null || true
fi

# Each target is single-threaded: they run as many at a time as there are cores (the same fuzzing, less wall time),
# and report in order.
fuzz_one() {
  local target=$1 exe=$build/tests/fuzz/${1}_reader_fuzz
  [ "$target" = body_list ] && exe=$build/tests/fuzz/body_list_fuzz
  mkdir -p "$fuzz/artifacts/$target"
  local rc=0
  "$exe" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -print_final_stats=0 \
    -artifact_prefix="$fuzz/artifacts/$target/" "$corpus/$target" >"$fuzz/$target.log" 2>&1 || rc=$?
  echo "$rc" >"$fuzz/$target.status"
}
all_targets="stl ply obj swatch image tile record x3p body_list"
jobs=$(nproc 2>/dev/null || echo 2)
echo "fuzz: $all_targets, ${seconds}s each, $jobs at a time"
rm -f "$fuzz"/*.status
for target in $all_targets; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
  fuzz_one "$target" &
done
wait
status=0
for target in $all_targets; do
  if [ "$(cat "$fuzz/$target.status" 2>/dev/null || echo 1)" != 0 ]; then
    echo "fuzz: $target found a failure; see $fuzz/$target.log and $fuzz/artifacts/$target/"
    tail -n 40 "$fuzz/$target.log"
    status=1
  else
    echo "fuzz: $target: $(grep -E "^#[0-9]+.*DONE" "$fuzz/$target.log" | tail -n 1 || true)"
  fi
done
exit $status
