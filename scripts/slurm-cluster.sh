#!/usr/bin/env bash
# A throwaway one-node Slurm cluster in a folder, for tests: munged, slurmctld and slurmd as plain processes (no
# systemd, no cgroups), their sockets, state, spool and logs all inside the folder.
#
#   scripts/slurm-cluster.sh start DIR   # starts the daemons, waits for an idle node, writes DIR/env
#   . DIR/env                            # SLURM_CONF for sbatch, squeue, sacct -c, scancel
#   scripts/slurm-cluster.sh stop DIR    # cancels every job, stops the daemons by PID
#
# Needs root (SlurmUser=root) and Debian's slurmctld, slurmd, slurm-client and munge.
set -euo pipefail

usage() { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[[ $# -eq 2 ]] || usage
action=$1
dir=$2

# A TCP port nothing listens on (by /proc/net/tcp, state 0A), from 20000-39999.
free_port() {
  local port hex
  while :; do
    port=$((20000 + RANDOM % 20000))
    hex=$(printf '%04X' "$port")
    grep -qE "^ *[0-9]+: [0-9A-F]+:$hex [0-9A-F]+:[0-9A-F]+ 0A" /proc/net/tcp /proc/net/tcp6 2>/dev/null || break
  done
  echo "$port"
}

write_config() {
  local node mem_mb ctld_port d_port
  node=$(hostname -s)
  # What the node offers jobs: all but 1 GiB of the machine, so --mem requests are checked against something real.
  mem_mb=$(awk '/MemTotal/ { printf "%d", $2 / 1024 - 1024 }' /proc/meminfo)
  ctld_port=$(free_port)
  d_port=$(free_port)
  cat > "$dir/slurm.conf" <<EOF
ClusterName=grain-test
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket,cred_expire=10
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
DefMemPerCPU=512
SchedulerParameters=batch_sched_delay=0,sched_interval=2
DependencyParameters=kill_invalid_depend
ReturnToService=2
MpiDefault=none
MailProg=/bin/true
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$mem_mb State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
  printf 'export SLURM_CONF=%q\n' "$dir/slurm.conf" > "$dir/env"
}

start_munge() {
  mkdir -p "$dir/munge"
  # munged refuses a socket or key whose folders others could change, and a socket whose folders are not
  # world-executable.
  chmod 0755 "$dir" "$dir/munge"
  dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
  chmod 0400 "$dir/munge/munge.key"
  munged --force --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed"
}

wait_for_idle_node() {
  local i
  for i in $(seq 1 150); do
    if sinfo -h -o '%T' 2>/dev/null | grep -qx idle; then return 0; fi
    sleep 0.2
  done
  echo "$0: the node did not become idle in 30 s; logs in $dir" >&2
  sinfo >&2 || true
  tail -n 20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
  return 1
}

start() {
  mkdir -p "$dir/state" "$dir/spool"
  dir=$(cd "$dir" && pwd)
  write_config
  start_munge
  export SLURM_CONF="$dir/slurm.conf"
  # setsid: the daemons outlive the shell that started them in their own session, so a caller's timeout cannot
  # kill them before `stop` has cancelled the jobs (which would leave stray slurmstepd processes).
  setsid slurmctld -i -f "$SLURM_CONF" < /dev/null > "$dir/slurmctld.out" 2>&1
  setsid slurmd -f "$SLURM_CONF" < /dev/null > "$dir/slurmd.out" 2>&1
  wait_for_idle_node
}

stop_pid_file() {
  local file=$1 pid i
  [[ -f $file ]] || return 0
  pid=$(cat "$file")
  kill "$pid" 2> /dev/null || return 0
  for i in $(seq 1 50); do
    kill -0 "$pid" 2> /dev/null || return 0
    sleep 0.1
  done
  kill -9 "$pid" 2> /dev/null || true
}

stop() {
  dir=$(cd "$dir" && pwd)
  export SLURM_CONF="$dir/slurm.conf"
  if [[ -f $SLURM_CONF ]]; then
    scancel --full --quiet --user=root 2> /dev/null || true
    local i
    for i in $(seq 1 50); do
      [[ -z $(squeue -h 2> /dev/null) ]] && break
      sleep 0.1
    done
  fi
  stop_pid_file "$dir/slurmd.pid"
  stop_pid_file "$dir/slurmctld.pid"
  stop_pid_file "$dir/munge/munged.pid"
}

case $action in
  start) start ;;
  stop) stop ;;
  *) usage ;;
esac
