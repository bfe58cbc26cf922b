#!/usr/bin/env bash
# End-to-end benchmark: `grain run --report` on real and demo parts, gathered into one JSON and one Markdown table
# (per stage wall seconds, the stages' peak RSS, µs and bytes per triangle, regions, seam_excess, machine, commit).
# scripts/bench_e2e.sh [OUT_DIR] [CASE ...]  (or scripts/bench.sh e2e ...); CASE picks cases by name: counter_mm
# fandisk bwb box panel huge. The shared-data cases skip when ../shared/data is absent; `huge` (the ~95 M-triangle
# panel, --memory 2G) runs only with GRAIN_BENCH_HUGE=1. GRAIN_BENCH_REPEAT=N (default 1) runs each case N times:
# the table gives the fastest run's figures and the median total, as shared machines vary from run to run.
# Needs jq (scripts/setup.sh installs it).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/out/bench-e2e}
shift || true
filters=("$@")
data=$root/../shared/data
[ -d "$data" ] && data=$(cd "$data" && pwd)
grain=$root/build/release/tools/grain
mkdir -p "$out/runs" "$out/inputs"
"$root/scripts/setup.sh"
GRAIN_TARGET=grain "$root/scripts/build.sh" "$root/build/release"

# name | input (data:PATH under shared data, demo:SHAPE:EDGE for a generated demo part) | grain run options
cases=(
  "counter_mm|data:meshes/counter_mm.stl|--edge 0.2"
  "fandisk|data:meshes/fandisk.obj|--edge 0.1"
  "bwb|data:meshes/bwb_ascii.stl|--edge 0.1"
  "box|demo:box:0.1|--edge 0.1"
  "panel|demo:panel:0.05|--memory 1G"
  "huge|demo:panel:0.025|--memory 2G"
)

wanted() {
  local name=$1
  if [ "$name" = huge ] && [ "${GRAIN_BENCH_HUGE:-0}" != 1 ]; then return 1; fi
  [ ${#filters[@]} -eq 0 ] && return 0
  local f
  for f in "${filters[@]}"; do [ "$f" = "$name" ] && return 0; done
  return 1
}

# The input file of a case, made when it is a generated panel; empty when its shared data is absent.
case_input() {
  local spec=$1
  case $spec in
    data:*)
      [ -f "$data/${spec#data:}" ] && echo "$data/${spec#data:}"
      return 0 ;;
    demo:*)
      local shape edge
      IFS=: read -r _ shape edge <<<"$spec"
      local file="$out/inputs/${shape}_$edge.stl"
      [ -f "$file" ] || "$grain" gen part --shape "$shape" --edge "$edge" -o "$file" >&2
      echo "$file" ;;
  esac
}

# One row of the table from a run's report, as JSON.
case_row() {
  local name=$1 input=$2 options=$3 report=$4
  jq --arg name "$name" --arg input "$input" --arg options "$options" '
    (.output.triangles) as $t
    | ([.stages[].wall_seconds] | add) as $wall
    | ([.stages[].peak_rss_bytes] | max) as $peak
    | {part: $name, input: $input, options: $options, triangles: $t,
       stage_wall_seconds: ([.stages[] | {(.stage): .wall_seconds}] | add),
       wall_seconds: $wall, peak_rss_bytes: $peak,
       us_per_triangle: ($wall * 1e6 / $t), bytes_per_triangle: ($peak / $t),
       regions: .plan.regions_count,
       seam_excess: {border: .output.seam_excess.border, all: .output.seam_excess.all, interior: .output.seam_excess.interior}}' "$report"
}

# The fastest of a case's runs as its row, with every run's total and their median (the lower one for an even count).
best_row() {
  local name=$1 input=$2 options=$3
  shift 3
  local report
  for report in "$@"; do case_row "$name" "$input" "$options" "$report"; done | jq -s '
    (map(.wall_seconds) | sort) as $walls
    | (min_by(.wall_seconds)) + {runs_wall_seconds: map(.wall_seconds),
                                 median_wall_seconds: $walls[(($walls | length) - 1) / 2 | floor]}'
}

repeat=${GRAIN_BENCH_REPEAT:-1}
[[ $repeat =~ ^[1-9][0-9]*$ ]] || { echo "GRAIN_BENCH_REPEAT must be a positive count, not '$repeat'" >&2; exit 2; }
rows=()
for entry in "${cases[@]}"; do
  IFS='|' read -r name spec options <<<"$entry"
  wanted "$name" || continue
  input=$(case_input "$spec")
  if [ -z "$input" ]; then
    echo "== $name: skipped ($data absent)"
    continue
  fi
  reports=()
  for ((k = 1; k <= repeat; k++)); do
    echo "== $name ($k/$repeat): grain run $input $options"
    # shellcheck disable=SC2086 # options is a list of words
    "$grain" run "$input" -o "$out/runs/$name.stl" --report "$out/runs/$name.$k.json" -q $options
    rm -f "$out/runs/$name.stl"
    reports+=("$out/runs/$name.$k.json")
  done
  rows+=("$(best_row "$name" "$input" "$options" "${reports[@]}")")
done

cpu=$(grep -m1 '^model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//' || true)
memory_kb=$(awk '/^MemTotal:/ {print $2}' /proc/meminfo)
commit=$(git -C "$root" rev-parse --short HEAD)
git -C "$root" diff --quiet HEAD 2>/dev/null || commit="$commit-dirty"
printf '%s\n' "${rows[@]}" | jq -s --arg cpu "$cpu" --argjson nproc "$(nproc)" --argjson memory_kb "$memory_kb" \
  --arg commit "$commit" --arg date "$(date -u +%Y-%m-%dT%H:%M:%SZ)" \
  '{machine: {nproc: $nproc, cpu: $cpu, memory_bytes: ($memory_kb * 1024)}, commit: $commit, date: $date,
    cases: .}' >"$out/e2e.json"

jq -r '
  def f(n): if . == null then "–" else (. * pow(10; n) | round / pow(10; n) | tostring) end;
  def s(name): .stage_wall_seconds[name] | f(1);
  "# grain end to end",
  "",
  "Machine: \(.machine.nproc) cores, \(.machine.cpu), \(.machine.memory_bytes / 1073741824 | f(1)) GiB; commit \(.commit); \(.date).",
  "Wall seconds per stage of `grain run --report` in the fastest of each case'"'"'s runs, and the median total; peak RSS is the largest of the stages'"'"' own peaks (each stage'"'"'s VmHWM); µs and bytes per output triangle (bytes: that peak).",
  "",
  "| part | options | triangles | ingest | texture | normals | label | plan | apply | merge | total s | median s (runs) | peak RSS MB | µs/tri | B/tri | regions | seam_excess border | seam_excess all | seam_excess interior |",
  "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
  (.cases[] | "| \(.part) | `\(.options)` | \(.triangles) | \(s("ingest")) | \(s("texture")) | \(s("normals")) | \(s("label")) | \(s("plan")) | \(s("apply")) | \(s("merge")) | \(.wall_seconds | f(1)) | \(.median_wall_seconds | f(1)) (\(.runs_wall_seconds | length)) | \(.peak_rss_bytes / 1e6 | f(0)) | \(.us_per_triangle | f(2)) | \(.bytes_per_triangle | f(1)) | \(.regions) | \(.seam_excess.border | f(2)) | \(.seam_excess.all | f(2)) | \(.seam_excess.interior | f(2)) |")
' "$out/e2e.json" >"$out/e2e.md"
echo "results in $out/e2e.json and $out/e2e.md"
