#!/usr/bin/env bash
# Starts a real single-node Slurm (Debian slurm-wlm + munge) for the cluster test, without
# systemd: munged, slurmctld and slurmd as background daemons with state under $1 (default
# /tmp/imurig-slurm). Installs the packages with apt when missing. Prints the node's state.
#
#   tests/cluster/slurm_up.sh [STATE_DIR]     then sbatch/squeue/sacct work
#   tests/cluster/slurm_down.sh [STATE_DIR]   stops the daemons
set -euo pipefail
state=${1:-/tmp/imurig-slurm}
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  apt-get update -qq && apt-get install -y -qq slurm-wlm munge >/dev/null
fi
mkdir -p "$state"/{spool,ctld,log,run}
host=$(hostname -s)
cpus=$(nproc)
mem_mb=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))

# munge: a key, then the daemon (it refuses group/world-writable key and dirs).
install -d -m 0700 -o munge -g munge /etc/munge /var/lib/munge /var/log/munge
install -d -m 0755 -o munge -g munge /run/munge
if [ ! -s /etc/munge/munge.key ]; then
  dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
  chown munge:munge /etc/munge/munge.key
  chmod 0400 /etc/munge/munge.key
fi
if ! munge -n >/dev/null 2>&1; then
  runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 50); do munge -n >/dev/null 2>&1 && break; sleep 0.1; done
fi
munge -n | unmunge >/dev/null

# slurm.conf: one node, no accounting daemon, no cgroups (a container has none to give).
mkdir -p /etc/slurm
cat >/etc/slurm/slurm.conf <<CONF
ClusterName=imurig-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/run/slurmctld.pid
SlurmdPidFile=$state/run/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
MaxArraySize=1001
NodeName=$host CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
if ! scontrol ping >/dev/null 2>&1 || ! scontrol ping | grep -q UP; then
  /usr/sbin/slurmctld
  /usr/sbin/slurmd
fi
for _ in $(seq 100); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then break; fi
  sleep 0.2
done
sinfo
