#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for the farm's tests and for
# trying `hbig farm`: installs Debian's slurm-wlm pieces and munge (through
# tools/setup.sh --slurm), writes a slurm.conf for localhost into its own
# folder (no cgroups, no accounting database), and starts munged, slurmctld
# and slurmd. Every Slurm command must then see that configuration:
#
#     eval "$(tools/slurm_local.sh start)"   # exports SLURM_CONF
#     build/release/tools/hbig farm submit ...
#     tools/slurm_local.sh stop
#
# Usage: tools/slurm_local.sh start|stop|status
# HBIG_SLURM_DIR (default /tmp/hbig-slurm) holds the configuration, state,
# spool and logs; the node gets every core and 90% of the memory. Needs root
# (the daemons run as root here, as a throwaway test cluster may).
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${HBIG_SLURM_DIR:-/tmp/hbig-slurm}
conf=$dir/slurm.conf
cmd=${1:-}

say() { echo "slurm_local: $*" >&2; }

stop() {
  for d in slurmd slurmctld; do
    pid=$(cat "$dir/$d.pid" 2>/dev/null || true)
    if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    fi
    rm -f "$dir/$d.pid"
  done
  # munged is left running: other Slurm clients of this machine may use it.
}

case "$cmd" in
start)
  [ "$(id -u)" -eq 0 ] || { say "must run as root (it starts munged, slurmctld and slurmd)"; exit 2; }
  tools/setup.sh --slurm >&2
  stop
  mkdir -p "$dir/state" "$dir/spool" "$dir/log"
  host=$(hostname -s)
  cpus=$(nproc)
  mem=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
  cat > "$conf" <<EOF
# Written by tools/slurm_local.sh: a one-node test cluster on $host.
ClusterName=hbig-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldPort=${HBIG_SLURMCTLD_PORT:-6817}
SlurmdPort=${HBIG_SLURMD_PORT:-6818}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MinJobAge=300
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
  export SLURM_CONF=$conf
  # munged with the key the package made; started once per machine.
  if ! pgrep -x munged >/dev/null; then
    mkdir -p /run/munge && chown munge:munge /run/munge 2>/dev/null || true
    if id munge >/dev/null 2>&1; then runuser -u munge -- /usr/sbin/munged; else /usr/sbin/munged --force; fi
  fi
  munge -n | unmunge >/dev/null || { say "munge does not work (see /var/log/munge/munged.log)"; exit 1; }
  slurmctld -f "$conf"
  slurmd -f "$conf"
  # Up when the node is idle.
  for _ in $(seq 100); do
    state=$(sinfo -h -N -o %T 2>/dev/null | head -1 || true)
    case "$state" in idle*|mixed*|allocated*) break ;; esac
    sleep 0.2
  done
  case "${state:-}" in
  idle*|mixed*|allocated*) ;;
  *) say "the node did not come up (state '${state:-none}'); logs in $dir/log"; stop; exit 1 ;;
  esac
  say "one-node cluster up on $host ($cpus CPUs, $mem MB), configuration $conf"
  echo "export SLURM_CONF=$conf"
  ;;
stop)
  stop
  say "stopped"
  ;;
status)
  export SLURM_CONF=$conf
  sinfo -N
  ;;
*)
  echo "usage: tools/slurm_local.sh start|stop|status" >&2
  exit 2
  ;;
esac
