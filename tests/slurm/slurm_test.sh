#!/usr/bin/env bash
# grain slurm against a real Slurm: a throwaway one-node cluster (scripts/slurm-cluster.sh) in a temporary folder.
#   1. the job graph on a small demo panel gives the same bytes as grain run;
#   2. a second submission is refused while the first one's jobs are queued;
#   3. an apply array task cancelled before it ran: the merge never runs and nothing stands at the output path;
#      the same command then submits only apply and merge, and finishes with the same bytes;
#   4. an sbatch that fails midway cancels the jobs submitted before it.
# Usage: slurm_test.sh GRAIN_EXECUTABLE. Exit 77 (skipped) without root or without Slurm's and munge's programs.
set -euo pipefail
grain=$(realpath "$1")
root=$(cd "$(dirname "$0")/../.." && pwd)

if [[ $(id -u) -ne 0 ]]; then echo "skipped: the throwaway cluster runs its daemons as root"; exit 77; fi
for program in slurmctld slurmd sbatch squeue scontrol scancel sinfo munged; do
  command -v "$program" > /dev/null || { echo "skipped: $program is not installed (scripts/setup.sh installs it)"; exit 77; }
done

tmp=$(mktemp -d)
cleanup() {
  "$root/scripts/slurm-cluster.sh" stop "$tmp/cluster" || true
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*" >&2
  for log in "$tmp"/cluster/slurmctld.log "$tmp"/*.slurm/logs/*.log; do
    [[ -f $log ]] && { echo "--- $log" >&2; tail -n 15 "$log" >&2; }
  done
  exit 1
}

mkdir "$tmp/cluster"
"$root/scripts/slurm-cluster.sh" start "$tmp/cluster"
# shellcheck disable=SC1091
. "$tmp/cluster/env"
cd "$tmp"

"$grain" gen part --shape panel --edge 0.8 -o part.stl > /dev/null
options=(--edge 0.8 --memory 256M --quiet)
"$grain" run part.stl -o reference.stl "${options[@]}" --threads 1 > /dev/null

# 1. The whole graph: six jobs, the apply array two tasks at a time.
start=$SECONDS
"$grain" slurm part.stl -o cluster.stl "${options[@]}" --work w1 --tasks 4 --max-running 2 --wait > submit1.txt ||
  fail "grain slurm --wait failed: $(cat submit1.txt)"
echo "graph of $(wc -l < w1.slurm/jobs.txt) jobs in $((SECONDS - start)) s"
[[ $(wc -l < w1.slurm/jobs.txt) -eq 6 ]] || fail "expected 6 jobs: $(cat w1.slurm/jobs.txt)"
cmp cluster.stl reference.stl || fail "the cluster's output differs from grain run's"
[[ ! -e w1 ]] || fail "the merge job left the work folder (no --keep-work)"
[[ $(ls w1.slurm/logs | grep -c '^apply_') -eq 4 ]] || fail "expected 4 apply task logs: $(ls w1.slurm/logs)"

# An sbatch that fails midway (an array beyond Slurm's MaxArraySize, 1001 by default): an error naming sbatch, and
# the four jobs submitted before it cancelled, so nothing is left queued.
if "$grain" slurm part.stl -o bad.stl "${options[@]}" --work w0 --tasks 5000 > bad.txt 2>&1; then
  fail "a submission of a 5000-task array succeeded"
fi
grep -q "grain: sbatch: failed" bad.txt || fail "no sbatch error: $(cat bad.txt)"
grep -q "cancelled the 4 jobs submitted before the failure" bad.txt || fail "no cancellation: $(cat bad.txt)"
for _ in $(seq 1 100); do
  [[ -z $(squeue --noheader 2> /dev/null) ]] && break
  sleep 0.1
done
[[ -z $(squeue --noheader 2> /dev/null) ]] || fail "jobs are left after a failed submission: $(squeue)"

# 2 and 3. Apply's last task cancelled while pending (one task at a time, so it cannot have started).
"$grain" slurm part.stl -o failed.stl "${options[@]}" --work w2 --tasks 4 --max-running 1 > submit2.txt
apply=$(awk '$1 == "apply" { print $2 }' w2.slurm/jobs.txt)
merge=$(awk '$1 == "merge" { print $2 }' w2.slurm/jobs.txt)
scancel "${apply}_3"
if "$grain" slurm part.stl -o failed.stl "${options[@]}" --work w2 --tasks 4 > refused.txt 2>&1; then
  fail "a second submission was accepted while the first one's jobs were queued"
fi
grep -q "still queued or running" refused.txt || fail "unexpected refusal: $(cat refused.txt)"
ids=$(awk '{ print $2 }' w2.slurm/jobs.txt | paste -sd,)
for _ in $(seq 1 300); do
  [[ -z $(squeue --noheader --jobs="$ids" 2> /dev/null) ]] && break
  sleep 0.2
done
[[ -z $(squeue --noheader --jobs="$ids" 2> /dev/null) ]] || fail "the jobs $ids did not end"
scontrol --oneliner show job "$merge" | grep -q "JobState=CANCELLED" ||
  fail "the merge job should be cancelled: $(scontrol --oneliner show job "$merge")"
[[ ! -e failed.stl ]] || fail "something stands at the output path after a failed job"
ls -a . | grep -q '^\.failed\.stl\.tmp' && fail "a temporary of the output was left"

"$grain" slurm part.stl -o failed.stl "${options[@]}" --work w2 --tasks 4 --max-running 1 --wait > submit3.txt ||
  fail "the resubmission failed: $(cat submit3.txt)"
[[ $(awk '{ print $1 }' w2.slurm/jobs.txt | paste -sd,) == apply,merge ]] ||
  fail "the resubmission should submit only apply and merge: $(cat w2.slurm/jobs.txt)"
cmp failed.stl reference.stl || fail "the resubmitted job's output differs from grain run's"
echo "slurm test passed"
