#!/usr/bin/env bash
# Stops the single-node Slurm of slurm_up.sh (slurmd, slurmctld; munged stays for others).
set -uo pipefail
state=${1:-/tmp/imurig-slurm}
for d in slurmd slurmctld; do
  if [ -s "$state/run/$d.pid" ]; then kill "$(cat "$state/run/$d.pid")" 2>/dev/null || true; fi
done
