#!/usr/bin/env bash
# A real single-node Slurm cluster on this machine, confined to it: for tests/map_slurm.rs and for
# trying launch_scripts/map.sbatch before a real cluster.
#
#   bash scripts/slurm-local.sh start          # munged, slurmctld, slurmd (as root)
#   bash scripts/slurm-local.sh exec CMD ...   # run a Slurm client (sbatch, squeue, ...) on it
#   bash scripts/slurm-local.sh status | stop
#
# One node named after `hostname -s`, with $SLURM_LOCAL_CPUS CPUs (default 2), one partition
# `local`. Everything lives in $SH_CARDIO_SLURM_DIR (default /var/lib/sh_cardio-slurm): slurm.conf,
# state, spool, logs, and a private munge key and socket (the machine's own munge, if any, is
# not touched).
#
# Confinement: the daemons run in a network namespace of their own whose only interface is
# loopback (`unshare -n`), so whatever they bind (slurmctld binds the wildcard address even with
# NoInAddrAny) and whatever the host name resolves to, they cannot listen on or reach a real
# interface; controller and node talk over 127.0.0.1. Besides 127.0.0.1 the namespace's `lo`
# gets 127.0.0.2/32: glibc's getaddrinfo(AI_ADDRCONFIG), which Slurm uses, finds no IPv4 address
# when 127.0.0.1 is the only one and Slurm then cannot bind at all. Clients enter the namespace
# (`exec` does it with nsenter), and so do the jobs slurmd starts. munge talks over a Unix
# socket. Nothing is started by systemd and nothing outside the directory above is written.
#
# Needs root and Debian's packages: apt-get install -y slurm-wlm munge iproute2 (and util-linux,
# always there, for unshare and nsenter).
set -euo pipefail
dir="${SH_CARDIO_SLURM_DIR:-/var/lib/sh_cardio-slurm}"
conf="$dir/slurm.conf"
cpus="${SLURM_LOCAL_CPUS:-2}"
node="$(hostname -s)"
export SLURM_CONF="$conf"

die() { echo "slurm-local: $*" >&2; exit 1; }

# The daemons' network namespace as a path for nsenter (from slurmctld's pid), if running.
netns() {
  local pid
  pid="$(cat "$dir/slurmctld.pid" 2>/dev/null)" || return 1
  kill -0 "$pid" 2>/dev/null || return 1
  echo "/proc/$pid/ns/net"
}

in_cluster() {
  local ns
  ns="$(netns)" || die "not running (start it with: bash scripts/slurm-local.sh start)"
  nsenter --net="$ns" -- "$@"
}

# Fails unless slurmctld and slurmd are in a network namespace other than this shell's.
check_confined() {
  local pidfile pid
  for pidfile in "$dir/slurmctld.pid" "$dir/slurmd.pid"; do
    pid="$(cat "$pidfile")"
    [ "$(readlink "/proc/$pid/ns/net")" != "$(readlink /proc/self/ns/net)" ] ||
      die "$(basename "$pidfile" .pid) runs in the machine's network namespace"
  done
}


write_config() {
  mkdir -p "$dir/ctld" "$dir/spool" "$dir/munge"
  chmod 700 "$dir/munge"
  if [ ! -s "$dir/munge/munge.key" ]; then
    head -c 1024 /dev/urandom > "$dir/munge/munge.key"
    chmod 400 "$dir/munge/munge.key"
  fi
  cat > "$conf" <<CONF
# written by scripts/slurm-local.sh: one node, this machine only
ClusterName=shcardio
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=$dir/ctld
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
MinJobAge=3600
KillWait=5
InactiveLimit=0
NodeName=$node NodeAddr=127.0.0.1 NodeHostname=$node CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
}

start() {
  [ "$(id -u)" = 0 ] || die "must run as root (it starts munged, slurmctld and slurmd)"
  for bin in munged slurmctld slurmd sbatch unshare nsenter ip; do
    command -v "$bin" >/dev/null || die "$bin not found: apt-get install -y slurm-wlm munge iproute2"
  done
  if netns >/dev/null && in_cluster scontrol ping 2>/dev/null | grep -q UP; then
    echo "slurm-local: already running (SLURM_CONF=$conf)"
    return 0
  fi
  stop quiet
  write_config
  munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
    --seed-file="$dir/munge/munged.seed"
  # One shell in a new network namespace starts the daemons; they fork into the background and
  # keep the namespace alive after the shell exits.
  unshare -n bash -c "
    set -e
    ip link set lo up
    ip addr add 127.0.0.2/32 dev lo
    slurmctld -f '$conf'
    slurmd -f '$conf' -N '$node'
  "
  local deadline=$((SECONDS + 120))
  until in_cluster sinfo -h -N -o '%T' 2>/dev/null | grep -Eq '^(idle|mixed|allocated)'; do
    if [ $SECONDS -ge $deadline ]; then
      echo "--- slurmctld.log"; tail -n 30 "$dir/slurmctld.log" 2>/dev/null || true
      echo "--- slurmd.log"; tail -n 30 "$dir/slurmd.log" 2>/dev/null || true
      die "the node did not come up within 120 s"
    fi
    sleep 0.5
  done
  check_confined || { stop quiet; exit 1; }
  echo "slurm-local: running: node $node with $cpus CPUs, partition local (SLURM_CONF=$conf)"
}

# Stops what start started, by the pid files it wrote.
stop() {
  local pidfile pid
  for pidfile in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munge/munged.pid"; do
    pid="$(cat "$pidfile" 2>/dev/null)" || continue
    if kill "$pid" 2>/dev/null; then
      for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    fi
    rm -f "$pidfile"
  done
  [ "${1:-}" = quiet ] || echo "slurm-local: stopped"
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) in_cluster scontrol ping && in_cluster sinfo ;;
  exec) shift; in_cluster "$@" ;;
  *) die "usage: $0 start | stop | status | exec CMD ..." ;;
esac
