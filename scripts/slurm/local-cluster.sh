#!/usr/bin/env bash
# A one-node Slurm cluster on localhost, brought up by hand (no systemd): for the test of the
# launcher, and for trying scripts/slurm/submit.sh on one machine.
#
#   scripts/slurm/local-cluster.sh start DIR   # writes DIR/slurm.conf, starts slurmctld and slurmd
#   scripts/slurm/local-cluster.sh stop DIR    # stops both by the PIDs in their pid files
#
# After `start`, `export SLURM_CONF=DIR/slurm.conf` makes sbatch, squeue and scontrol use it.
# Needs Debian's slurm-wlm (scripts/test installs it when missing) and root (slurmd runs jobs as
# their user). Authentication is auth/none: the cluster listens on localhost only.
set -euo pipefail

ACTION="${1:?usage: local-cluster.sh start|stop DIR}"
DIR="${2:?usage: local-cluster.sh start|stop DIR}"
mkdir -p "$DIR"
DIR="$(cd "$DIR" && pwd)"
CONF="$DIR/slurm.conf"

stop() {
  local f pid
  for f in "$DIR/slurmd.pid" "$DIR/slurmctld.pid"; do
    [ -f "$f" ] || continue
    pid="$(cat "$f")"
    if kill "$pid" 2>/dev/null; then
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$f"
  done
}

case "$ACTION" in
  stop) stop; exit 0 ;;
  start) ;;
  *) echo "local-cluster.sh: unknown action \`$ACTION\` (start or stop)" >&2; exit 2 ;;
esac

for b in slurmctld slurmd sbatch scontrol; do
  command -v "$b" >/dev/null || { echo "local-cluster.sh: $b is missing (apt-get install slurm-wlm)" >&2; exit 2; }
done
# The node as slurmd sees it (CPUs, sockets, cores, memory), named localhost.
HW="$(slurmd -C | head -n1 | sed -E 's/^NodeName=[^ ]+ //; s/ UpTime=.*//')"
mkdir -p "$DIR/state" "$DIR/spool"
cat > "$CONF" <<EOF
ClusterName=fabco-local
SlurmctldHost=localhost
SlurmUser=root
AuthType=auth/none
CredType=cred/none
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
DefMemPerCPU=1000
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
NodeName=localhost NodeAddr=127.0.0.1 $HW State=UNKNOWN
PartitionName=local Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$CONF"
stop # anything left from an earlier start of this folder
slurmctld -f "$CONF"
slurmd -f "$CONF" -N localhost
for _ in $(seq 100); do
  if scontrol show node localhost 2>/dev/null | grep -qE 'State=IDLE'; then
    echo "local-cluster.sh: one-node cluster up ($HW); export SLURM_CONF=$CONF"
    exit 0
  fi
  sleep 0.2
done
echo "local-cluster.sh: the node did not become idle; see $DIR/slurmctld.log and $DIR/slurmd.log" >&2
scontrol show node localhost >&2 || true
stop
exit 1
