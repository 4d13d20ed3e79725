#!/usr/bin/env bash
# Bring up a single-node SLURM on this (Debian) host for the tests: tests/test_slurm.py runs the
# tiny workflow through profiles/slurm on it.  Idempotent: a cluster that already answers is kept.
#   bash scripts/ci/slurm-up.sh          install slurm-wlm + munge if missing, configure, start
#   bash scripts/ci/slurm-up.sh down     stop the daemons this script started
# Needs root and Debian's package registry (apt-get).  Exits non-zero with one line on stderr if
# the cluster cannot be brought up; .ci/run goes on without it and tests/test_slurm.py skips.
# What it sets up (22.05, no accounting daemon, so `sacct` has nothing to report: the profile's
# status command is squeue, and completed jobs stay visible to squeue for MinJobAge = 300 s):
#   one node (this host, its CPUs and memory as `slurmd -C` reports them), one partition `debug`,
#   cons_tres with CR_Core_Memory, so that --cpus-per-task and --mem are what a job is given.
set -euo pipefail

CONF_DIR=/etc/slurm
CONF=$CONF_DIR/slurm.conf
LOG_DIR=/var/log/slurm
PARTITION=${SLURM_CI_PARTITION:-debug}
STATE_BASE=/var/spool/bearstudy-slurm

say() { echo "slurm-up: $*" >&2; }
fail() { say "FAILED: $*"; exit 1; }

stop() {
  for d in slurmd slurmctld; do
    if [ -f "/run/$d.pid" ] && kill -0 "$(cat "/run/$d.pid")" 2>/dev/null; then
      kill "$(cat "/run/$d.pid")" || true
    fi
  done
}

if [ "${1:-up}" = down ]; then
  stop
  exit 0
fi

# A cluster that already answers with an idle or mixed node: nothing to do.
if command -v sinfo >/dev/null && timeout 5 sinfo -h -p "$PARTITION" -o %t 2>/dev/null \
    | grep -Eq '^(idle|mix|alloc)'; then
  say "a SLURM cluster already answers (partition $PARTITION); kept as it is"
  exit 0
fi

[ "$(id -u)" = 0 ] || fail "needs root (to install packages and start the daemons)"

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
    || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
  command -v apt-get >/dev/null || fail "apt-get not found: install slurm-wlm and munge by hand"
  say "installing slurm-wlm and munge (apt-get)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null || fail "apt-get update failed"
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null \
    || fail "apt-get install slurm-wlm munge failed"
fi

# munge: one key for this host, started once.
mkdir -p /etc/munge /var/log/munge /var/lib/munge /run/munge
if [ ! -s /etc/munge/munge.key ]; then
  mungekey --create --keyfile=/etc/munge/munge.key >/dev/null 2>&1 \
    || dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
fi
chown -R munge:munge /etc/munge /var/log/munge /var/lib/munge /run/munge
chmod 0700 /etc/munge && chmod 0600 /etc/munge/munge.key
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  runuser -u munge -- /usr/sbin/munged 2>/dev/null || /usr/sbin/munged --force \
    || fail "munged did not start"
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
  munge -n | unmunge >/dev/null 2>&1 || fail "munge does not answer"
fi

# slurm.conf for this host: CPUs and memory as slurmd itself detects them.
host=$(hostname -s)
node=$(slurmd -C | head -1)
case "$node" in NodeName=*) ;; *) fail "slurmd -C gave no node line: $node" ;; esac
node=${node/NodeName=* CPUs/NodeName=$host CPUs}
mkdir -p "$CONF_DIR" "$LOG_DIR" "$STATE_BASE/ctld" "$STATE_BASE/d"
cat > "$CONF" <<CONF
# Written by scripts/ci/slurm-up.sh: a single-node cluster for the tests.
ClusterName=bearstudy-ci
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MinJobAge=300
ReturnToService=2
SchedulerType=sched/backfill
SlurmctldTimeout=30
SlurmdTimeout=30
StateSaveLocation=$STATE_BASE/ctld
SlurmdSpoolDir=$STATE_BASE/d
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=$LOG_DIR/slurmctld.log
SlurmdLogFile=$LOG_DIR/slurmd.log
$node State=UNKNOWN
PartitionName=$PARTITION Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

stop
sleep 0.5
# -c: start from a clean job state (a previous run's jobs are not wanted here)
/usr/sbin/slurmctld -c || fail "slurmctld did not start (see $LOG_DIR/slurmctld.log)"
/usr/sbin/slurmd || fail "slurmd did not start (see $LOG_DIR/slurmd.log)"
for _ in $(seq 100); do
  state=$(sinfo -h -p "$PARTITION" -o %t 2>/dev/null || true)
  case "$state" in
    idle*|mix*|alloc*) say "up: node $host ($(echo "$node" | grep -o 'CPUs=[0-9]*'), \
$(echo "$node" | grep -o 'RealMemory=[0-9]*') MB), partition $PARTITION"; exit 0 ;;
    down*|drain*) scontrol update nodename="$host" state=resume >/dev/null 2>&1 || true ;;
  esac
  sleep 0.2
done
fail "node $host did not become idle (sinfo: ${state:-no answer}; see $LOG_DIR/slurmd.log)"
