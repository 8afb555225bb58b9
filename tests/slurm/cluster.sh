#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for the sweep's Slurm test:
# `cluster.sh start STATE_DIR` brings up munged, slurmctld and slurmd (about
# a minute on a cold machine) and waits until the node is idle;
# `cluster.sh stop STATE_DIR` stops the daemons it started. Needs root and
# Debian's slurm-wlm and munge (.ci/run installs them). The state lives in
# STATE_DIR, so every start is a fresh cluster (no stale jobs or node states).
set -euo pipefail
cmd=${1:?usage: cluster.sh start|stop STATE_DIR}
S=${2:?usage: cluster.sh start|stop STATE_DIR}

stop() {
  for p in slurmd slurmctld; do
    if [ -s "$S/$p.pid" ]; then kill "$(cat "$S/$p.pid")" 2>/dev/null || true; fi
  done
}

if [ "$cmd" = stop ]; then
  stop
  exit 0
fi

for tool in munged mungekey slurmctld slurmd sbatch squeue scontrol; do
  command -v "$tool" >/dev/null || { echo "cluster.sh: $tool not found (apt-get install slurm-wlm munge)" >&2; exit 2; }
done
[ "$(id -u)" = 0 ] || { echo "cluster.sh: needs root (it writes /etc/slurm and starts daemons)" >&2; exit 2; }

MARK="# A throwaway test cluster written by ibrod's tests/slurm/cluster.sh"
if [ -e /etc/slurm/slurm.conf ] && ! grep -qxF "$MARK" /etc/slurm/slurm.conf; then
  echo "cluster.sh: /etc/slurm/slurm.conf is not this script's: this machine has a Slurm of its own, which the test leaves alone" >&2
  exit 2
fi
# Daemons of an earlier test cluster (their state folder may be gone).
if [ -e /etc/slurm/slurm.conf ]; then
  pkill -x slurmd 2>/dev/null || true
  pkill -x slurmctld 2>/dev/null || true
  for _ in $(seq 50); do pgrep -x slurmctld >/dev/null || pgrep -x slurmd >/dev/null || break; sleep 0.1; done
fi

H=$(hostname -s)
mkdir -p "$S/ctld" "$S/d" "$S/log"

# MUNGE: a key owned by munge, its socket folder, the daemon.
if [ ! -s /etc/munge/munge.key ]; then mungekey; fi
chown munge:munge /etc/munge/munge.key
chmod 0400 /etc/munge/munge.key
install -d -o munge -g munge -m 0755 /run/munge
if ! pgrep -x munged >/dev/null; then runuser -u munge -- /usr/sbin/munged; fi
for _ in $(seq 50); do munge -n | unmunge >/dev/null 2>&1 && break; sleep 0.2; done
munge -n | unmunge >/dev/null

# A real memory well below what slurmd finds, so the node is not drained.
mem=$(( $(awk '/MemTotal/ {print int($2/1024)}' /proc/meminfo) / 2 ))
mkdir -p /etc/slurm
cat > /etc/slurm/slurm.conf <<CONF
$MARK
ClusterName=ibrodtest
SlurmctldHost=$H
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
StateSaveLocation=$S/ctld
SlurmdSpoolDir=$S/d
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/log/slurmctld.log
SlurmdLogFile=$S/log/slurmd.log
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MailProg=/bin/true
MinJobAge=600
# A requeued job waits this long before it starts again (default 120 s).
AuthInfo=cred_expire=5
SchedulerParameters=sched_interval=2
NodeName=$H NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$H Default=YES MaxTime=INFINITE State=UP
CONF
# cgroup/v2 wants systemd; v1's plugin touches no cgroup with linuxproc and task/none.
echo 'CgroupPlugin=cgroup/v1' > /etc/slurm/cgroup.conf

stop
slurmctld -c
slurmd
for _ in $(seq 120); do
  state=$(sinfo -h -N -o %t 2>/dev/null | head -n1 || true)
  [ "$state" = idle ] && { echo "cluster.sh: node $H idle"; exit 0; }
  sleep 1
done
echo "cluster.sh: the node did not become idle (state '${state:-?}')" >&2
sinfo -R >&2 || true
tail -n 20 "$S/log/slurmctld.log" "$S/log/slurmd.log" >&2 || true
exit 1
