#!/usr/bin/env bash
# A full disk in every stage: the work folder and the output on a small tmpfs; before each stage of `grain run`
# (--stage), a filler file takes all but a few kilobytes of it. The stage must exit 4 naming a file on that disk,
# with nothing at the output path; once the filler is gone, the same command finishes the stage. The output at the
# end has the bytes of an uninterrupted run.
# Usage: disk_full_test.sh GRAIN_EXECUTABLE. Exit 77 (skipped) when a tmpfs cannot be mounted (not root).
set -euo pipefail
grain=$(realpath "$1")
tmp=$(mktemp -d)
disk=$tmp/disk
mkdir "$disk"
if ! mount -t tmpfs -o size=96m tmpfs "$disk" 2> /dev/null; then
  rmdir "$disk" "$tmp"
  echo "skipped: cannot mount a tmpfs here (needs root)"
  exit 77
fi
trap 'umount "$disk"; rm -rf "$tmp"' EXIT
cd "$tmp"

"$grain" gen part --shape panel --edge 0.5 -o part.stl > /dev/null
# A texture of the user's, off the small disk: the plan stage itself meets the full disk, not the built-in
# leather's file.
"$grain" gen texture --kind leather --size 512 --pitch 0.05 -o grain.exr > /dev/null
grain_options=(--edge 0.5 --texture grain.exr --pixel-size 0.05 --texture-tiles --memory 256M --quiet)
"$grain" run part.stl -o reference.stl "${grain_options[@]}" > /dev/null
job=(run part.stl -o "$disk/out.stl" "${grain_options[@]}" --work "$disk/w" --keep-work)

fill_disk() {
  local free
  free=$(df --output=avail -B1 "$disk" | tail -n 1)
  fallocate -l $((free - 16384)) "$disk/filler"
}

for stage in ingest normals label plan apply merge; do
  fill_disk
  rc=0
  "$grain" "${job[@]}" --stage "$stage" > "full_$stage.log" 2>&1 || rc=$?
  rm "$disk/filler"
  if [[ $rc -ne 4 ]]; then
    echo "FAIL: $stage on a full disk exited $rc, not 4:" >&2
    cat "full_$stage.log" >&2
    exit 1
  fi
  grep -q "grain: $disk/" "full_$stage.log" || { echo "FAIL: $stage: no file named:" >&2; cat "full_$stage.log" >&2; exit 1; }
  [[ ! -e $disk/out.stl ]] || { echo "FAIL: $stage: an output stands after the failure" >&2; exit 1; }
  if ls -a "$disk" | grep -q '^\.out\.stl\.tmp'; then
    echo "FAIL: $stage: a temporary of the output was left" >&2
    exit 1
  fi
  echo "$stage: $(grep -v 'work folder' "full_$stage.log" | head -n 1)"
  "$grain" "${job[@]}" --stage "$stage" > /dev/null || { echo "FAIL: $stage did not resume with room" >&2; exit 1; }
done
cmp "$disk/out.stl" reference.stl || { echo "FAIL: the output differs from an uninterrupted run's" >&2; exit 1; }
echo "disk full test passed"
