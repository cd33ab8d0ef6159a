#!/usr/bin/env bash
# A one-node Slurm cluster on loopback for the farm tests: munged, slurmctld and slurmd as root,
# with every file (configuration, munge key and socket, state, spool, logs, pid files) under DIR
# and every address 127.0.0.1. Nothing under /etc is read or written: clients find the cluster
# through SLURM_CONF=DIR/slurm.conf.
#
#   cluster.sh start DIR   start the daemons and wait until the node takes jobs; writes
#                          DIR/status: "ok"; "skip: <reason>" when Slurm cannot run here (not
#                          root, packages missing: exit 0, and the tests report the reason as a
#                          skip); "fail: <reason>" when it should but a daemon does not come up
#                          (exit 1: a real failure, as on CI, which runs as root with the
#                          packages).
#   cluster.sh stop DIR    stop the daemons by the pids in their pid files (never by name).
#   cluster.sh env DIR     print the export line for SLURM_CONF.
#
# Ports: SELECTIVE_SLURM_PORT (slurmctld) and that + 1 (slurmd). The default is derived from
# DIR's path (10000 to 29998, below the ephemeral range), so clusters of two build folders on one
# machine, and a real cluster on Slurm's own 6817/6818, are not in each other's way.
set -uo pipefail

cmd="${1:-}"
dir="${2:-}"
if [ -z "$cmd" ] || [ -z "$dir" ]; then
  echo "usage: cluster.sh start|stop|env DIR" >&2
  exit 2
fi
mkdir -p "$dir"
dir="$(cd "$dir" && pwd)"
port="${SELECTIVE_SLURM_PORT:-$(( 10000 + ($(printf '%s' "$dir" | cksum | cut -d' ' -f1) % 10000) * 2 ))}"
node="selective1"
partition="farmtest"

skip() {
  echo "skip: $*" > "$dir/status"
  echo "cluster.sh: not started: $*" >&2
  exit 0
}

fail() {
  stop_all >/dev/null 2>&1  # whichever daemons did start
  echo "fail: $*" > "$dir/status"
  echo "cluster.sh: failed: $*" >&2
  for log in "$dir"/log/*; do
    [ -s "$log" ] && { echo "--- $log (last lines)" >&2; tail -n 5 "$log" >&2; }
  done
  exit 1
}

# Stops one daemon by the pid in its pid file: TERM, then KILL after 10 s.
stop_pid() {
  local name="$1" file="$2"
  [ -f "$file" ] || return 0
  local pid
  pid="$(cat "$file" 2>/dev/null)"
  rm -f "$file"
  case "$pid" in ''|*[!0-9]*) return 0 ;; esac
  kill -0 "$pid" 2>/dev/null || return 0
  kill -TERM "$pid" 2>/dev/null
  for _ in $(seq 1 100); do
    kill -0 "$pid" 2>/dev/null || { echo "cluster.sh: stopped $name (pid $pid)"; return 0; }
    sleep 0.1
  done
  kill -KILL "$pid" 2>/dev/null
  echo "cluster.sh: killed $name (pid $pid)"
}

stop_all() {
  # Jobs still running belong to slurmd's step daemons; cancelling first lets them end cleanly.
  if [ -f "$dir/slurm.conf" ] && [ -f "$dir/slurmctld.pid" ] && command -v scancel >/dev/null; then
    SLURM_CONF="$dir/slurm.conf" timeout 10 scancel --full --quiet --partition="$partition" 2>/dev/null || true
  fi
  stop_pid slurmd "$dir/slurmd.pid"
  stop_pid slurmctld "$dir/slurmctld.pid"
  stop_pid munged "$dir/munged.pid"
}

case "$cmd" in
  env)
    echo "export SLURM_CONF=$dir/slurm.conf"
    exit 0
    ;;
  stop)
    stop_all
    # Tests run by hand after this find no cluster, and say so, rather than failing on sbatch.
    [ -f "$dir/status" ] && echo "skip: the cluster was stopped (tests/slurm/cluster.sh stop $dir)" > "$dir/status"
    exit 0
    ;;
  start) ;;
  *)
    echo "cluster.sh: unknown command \"$cmd\" (start, stop or env)" >&2
    exit 2
    ;;
esac

rm -f "$dir/status"
[ "$(id -u)" -eq 0 ] || skip "needs root (munged, slurmctld and slurmd run as root; CI runs as root)"
for p in munged mungekey slurmctld slurmd sbatch squeue scancel scontrol; do
  command -v "$p" >/dev/null || PATH="$PATH:/usr/sbin" command -v "$p" >/dev/null ||
    skip "$p not found (install Debian's slurm-wlm and munge: bash .ci/install-deps.sh)"
done
export PATH="$PATH:/usr/sbin"

stop_all  # leftovers of an earlier run in the same folder
rm -rf "$dir/state" "$dir/spool" "$dir/munge"
mkdir -p "$dir/state" "$dir/spool" "$dir/munge" "$dir/log"
chmod 0700 "$dir/munge"

# munge: a key of our own and a socket in DIR. --force: the build folder's parents may be
# writable by others, which munged otherwise refuses.
mungekey --create --keyfile="$dir/munge/munge.key" --force >/dev/null 2>&1 ||
  fail "mungekey could not create a key in $dir/munge"
chmod 0400 "$dir/munge/munge.key"
munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
  --pid-file="$dir/munged.pid" --log-file="$dir/log/munged.log" \
  --seed-file="$dir/munge/munge.seed" >/dev/null 2>&1 ||
  fail "munged did not start (see $dir/log/munged.log)"

host="$(hostname -s)"
cpus="$(nproc)"
mem_mb=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
cat > "$dir/slurm.conf" <<CONF
# Written by tests/slurm/cluster.sh: one node on loopback, nothing outside $dir.
ClusterName=selectivetest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
# Schedule at every event, not at most every 2 s: tasks of a test array follow each other fast.
SchedulerParameters=sched_min_interval=0
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
# Short waits: the tests cancel tasks and end quickly.
KillWait=5
MinJobAge=600
InactiveLimit=0
SlurmdTimeout=60
NodeName=$node NodeHostname=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=$partition Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$dir/slurm.conf"

slurmctld -i >"$dir/log/slurmctld.out" 2>&1 ||
  fail "slurmctld did not start (see $dir/log/slurmctld.log and slurmctld.out)"
slurmd -N "$node" >"$dir/log/slurmd.out" 2>&1 ||
  fail "slurmd did not start (see $dir/log/slurmd.log and slurmd.out)"

# Up when the node is idle (it registers within a second or two).
for _ in $(seq 1 150); do
  state="$(sinfo -h -n "$node" -o %T 2>/dev/null | head -1)"
  case "$state" in
    idle*|mixed*|allocated*)
      echo ok > "$dir/status"
      echo "cluster.sh: started (munged, slurmctld, slurmd; SLURM_CONF=$dir/slurm.conf; node $state)"
      exit 0 ;;
  esac
  sleep 0.2
done
fail "the node did not become idle within 30 s (state \"$state\"; see $dir/log/)"
