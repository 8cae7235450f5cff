#!/bin/bash
# Fit a fleet of sessions as a Slurm job array: each task fits its share of the manifest
# (every N-th session) into results/, one directory per session, skipping sessions already
# fitted by the same software version (so resubmitting the array resumes). Then reduce:
#
#   sbatch --array=0-99 deploy/slurm/fit-array.sh fleet.txt results/
#   imurig-analyze report results/report-inputs --out report/
#
# fleet.txt: one session path per line (relative to the manifest's directory). The array's
# size is the shard count: keep --array=0-(N-1) and N below equal.
#SBATCH --job-name=imurig-fit
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --output=imurig-fit-%A_%a.out
set -euo pipefail
manifest=${1:?usage: fit-array.sh MANIFEST OUT_DIR}
out=${2:?usage: fit-array.sh MANIFEST OUT_DIR}
count=${SLURM_ARRAY_TASK_COUNT:?run with sbatch --array=0-(N-1)}
exec imurig-analyze fit --manifest "$manifest" --shard "env/$count" --out "$out" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}"
