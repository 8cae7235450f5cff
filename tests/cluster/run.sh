#!/usr/bin/env bash
# The cluster path on a real single-node Slurm (slurm_up.sh: Debian slurm-wlm + munge):
# 8 simulated sessions, a 4-task array of `imurig-analyze fit --manifest --shard env/4`, and
# the checks that the array's per-session results and its report (reduced from the report
# inputs, no session read again) equal the one-machine run's, that the reduction equals the
# report made from the sessions themselves, and that a repeated task skips finished work.
# Prints the wall time of the array and of the one-machine run.
#
#   tests/cluster/run.sh [WORK_DIR]     (default target/cluster-test; needs root for apt/munge)
set -euo pipefail
cd "$(dirname "$0")/../.."
work=${1:-target/cluster-test}
work=$(mkdir -p "$work" && cd "$work" && pwd)
rm -rf "$work"/{sessions,res-slurm,res-one,rep-slurm,rep-one,rep-direct,logs}
mkdir -p "$work"/{sessions,logs}

cargo build --release --locked -p imurig-capture -p imurig-analyze
cap=$PWD/target/release/imurig-capture
ana=$PWD/target/release/imurig-analyze

echo "cluster: recording 8 simulated sessions (one fleet: the truth seed is fixed)"
{ cat capture/examples/rigs/sim.toml; printf '\n[sim]\ntruth_seed = 5\n'; } >"$work/rig.toml"
: >"$work/manifest.txt"
for k in 1 2 3 4 5 6 7 8; do
  # Session ids are made of the start second: one run an hour, as the demo does.
  "$cap" record --sim --rig "$work/rig.toml" --seed "$k" --plan six-position --no-fit \
    --start-unix-s $((1800000000 + 3600 * k)) \
    --out "$work/sessions/run-$k.mcap" >/dev/null 2>&1
  echo "sessions/run-$k.mcap" >>"$work/manifest.txt"
done

bash tests/cluster/slurm_up.sh "$work/slurm-state"
trap 'bash tests/cluster/slurm_down.sh "$work/slurm-state"' EXIT

cat >"$work/array.sh" <<JOB
#!/bin/bash
#SBATCH --job-name=imurig-fleet
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=$work/logs/task-%a.out
exec "$ana" fit --manifest "$work/manifest.txt" --shard env/4 --out "$work/res-slurm" --jobs 1
JOB
start=$(date +%s%N)
sbatch --wait "$work/array.sh"
slurm_ms=$(( ($(date +%s%N) - start) / 1000000 ))
cat "$work"/logs/task-*.out
for a in 0 1 2 3; do
  grep -q "shard $a/4: 2 session(s) fitted" "$work/logs/task-$a.out" \
    || { echo "FAIL: task $a did not fit its 2 sessions"; exit 1; }
done

start=$(date +%s%N)
"$ana" fit --manifest "$work/manifest.txt" --out "$work/res-one" --jobs 1 >/dev/null
one_ms=$(( ($(date +%s%N) - start) / 1000000 ))

fail=0
# Per-session results: identical bytes (fits, window CSVs, report inputs, markers).
diff -r "$work/res-slurm/sessions" "$work/res-one/sessions" >/dev/null \
  || { echo "FAIL: per-session results differ between the array and one machine"; fail=1; }
"$ana" report "$work/res-slurm/report-inputs" --out "$work/rep-slurm" >/dev/null 2>&1
"$ana" report "$work/res-one/report-inputs" --out "$work/rep-one" >/dev/null 2>&1
diff -r "$work/rep-slurm/tables" "$work/rep-one/tables" >/dev/null \
  || { echo "FAIL: the array's report differs from the one-machine report"; fail=1; }
# The reduction is exact: the tables of the report made from the sessions themselves (up
# to the summation order of the pooled fits, the last bits).
"$ana" report "$work"/sessions/*.mcap --out "$work/rep-direct" >/dev/null 2>&1
python3 tests/cluster/same_tables.py "$work/rep-one/tables" "$work/rep-direct/tables" \
  || { echo "FAIL: the reduced report differs from the report of the sessions"; fail=1; }
# Resumable: a repeated task finds its results and fits nothing.
SLURM_ARRAY_TASK_ID=2 SLURM_ARRAY_TASK_MIN=0 "$ana" fit --manifest "$work/manifest.txt" \
  --shard env/4 --out "$work/res-slurm" >"$work/logs/rerun.out"
grep -q "0 session(s) fitted, 2 already done" "$work/logs/rerun.out" \
  || { echo "FAIL: the repeated task did not skip its finished sessions"; cat "$work/logs/rerun.out"; fail=1; }

echo "cluster: 4-task Slurm array over 8 sessions $slurm_ms ms wall (submit to last task done), one machine (1 thread) $one_ms ms"
[ "$fail" -eq 0 ] && echo "cluster: all checks passed"
exit "$fail"
