#!/usr/bin/env bash
# Kill points across a whole `grain run`: SIGTERM and SIGKILL in every stage (12 in all), each sent as a phase of
# that stage starts (its progress line), each run resuming the folder the one before left. After each: SIGTERM
# exits 143 with nothing at the output path and no temporary beside it, SIGKILL leaves nothing at the output path;
# the last run finishes with the bytes of an uninterrupted run.
# Usage: kill_resume_test.sh GRAIN_EXECUTABLE
set -euo pipefail
grain=$(realpath "$1")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"

"$grain" gen part --shape panel --edge 0.3 -o part.stl > /dev/null
options=(--edge 0.3 --memory 256M --work w --keep-work)
"$grain" run part.stl -o reference.stl --edge 0.3 --memory 256M --threads 1 --quiet > /dev/null

# stage:phase:signal, in the order the run reaches them.
points=(
  "ingest:distribute:TERM" "ingest:encode:KILL"
  "normals:smooth 2:TERM" "normals:write:KILL"
  "label:shared:TERM" "label:cones:KILL"
  "plan:seeds:TERM" "plan:bands:KILL"
  "apply:creases:TERM" "apply:displace:KILL"
  "merge:write:TERM" "merge:write:KILL"
)
landed=0
for point in "${points[@]}"; do
  IFS=: read -r stage phase signal <<< "$point"
  "$grain" run part.stl -o out.stl "${options[@]}" > run.log 2>&1 &
  pid=$!
  until grep -q "^$stage: $phase: .* to do$" run.log; do
    kill -0 "$pid" 2> /dev/null || break
    sleep 0.01
  done
  kill -s "$signal" "$pid" 2> /dev/null || true
  rc=0
  wait "$pid" 2> /dev/null || rc=$?  # (bash's "Killed" notice goes to the null device)
  case "$signal:$rc" in
    TERM:143 | KILL:137) landed=$((landed + 1)) ;;
    *:0) echo "$point: the run had finished" ;;
    *) echo "FAIL: $point: exit $rc" >&2; cat run.log >&2; exit 1 ;;
  esac
  if [[ $rc -ne 0 && -e out.stl ]]; then
    echo "FAIL: $point: an output file stands after exit $rc" >&2
    exit 1
  fi
  if [[ $rc -eq 143 ]]; then
    grep -q "the same command resumes" run.log || { echo "FAIL: $point: no resume hint" >&2; cat run.log >&2; exit 1; }
    [[ ! -d w/tmp ]] || { echo "FAIL: $point: SIGTERM left the stage's temporaries: $(ls -R w/tmp | head)" >&2; exit 1; }
    if ls -a | grep -q '^\.out\.stl\.tmp'; then
      echo "FAIL: $point: SIGTERM left a temporary of the output" >&2
      exit 1
    fi
  fi
  rm -f out.stl
done
echo "$landed of ${#points[@]} kill points landed"
[[ $landed -ge 10 ]] || { echo "FAIL: fewer than 10 kill points landed; the part is too small for this machine" >&2; exit 1; }
"$grain" run part.stl -o out.stl "${options[@]}" --quiet > /dev/null
cmp out.stl reference.stl || { echo "FAIL: the resumed run's output differs from an uninterrupted run's" >&2; exit 1; }
echo "kill and resume test passed"
