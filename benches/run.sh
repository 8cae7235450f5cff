#!/usr/bin/env bash
# imurig benchmarks: generates the fleet data set with the simulated recorder, measures every
# figure of issue 7 and prints one table (figure | value | target | met). See benches/README.md.
#
#   benches/run.sh            full run (about 45 min: 2 x 15-min sessions of 16 IMUs at 1 kHz,
#                             the Python pipeline on one of them, 10 min of real-time recording)
#   benches/run.sh --quick    fast check (about 10 min: 5-min sessions, 60 s of recording)
#   benches/run.sh --quick --only-analyzer   the data set, the analyzer figures and the
#                             report at fleet size only (no Python, simulator or recorder)
#
# Environment: BENCH_DATA (default target/bench-data), BENCH_REPS (best of N timings, default 3),
# BENCH_PY_FILES (`first`: the Python pipeline reads the first data-set session, default;
# `all`: every data-set session), BENCH_SKIP_RECORDER=1, BENCH_SKIP_PYTHON=1.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
cd "$root"

quick=0
only_analyzer=0
for a in "$@"; do
    case "$a" in
        --quick) quick=1 ;;
        --only-analyzer) only_analyzer=1 ;;
        -h | --help)
            sed -n '2,12p' "$0"
            exit 0
            ;;
        *)
            echo "run.sh: unknown argument $a (use --quick, --only-analyzer)" >&2
            exit 2
            ;;
    esac
done

data="${BENCH_DATA:-$root/target/bench-data}"
reps="${BENCH_REPS:-3}"
py_files="${BENCH_PY_FILES:-first}"
rig16="$here/data/fleet16.toml"
rig8="$here/data/fleet8.toml"
if [[ $quick == 1 ]]; then
    mode=quick
    long_plan="$here/data/fleet-5min.toml"
    short_plan="$here/data/fleet-short.toml"
    rec_plan="$here/data/recorder-60s.toml"
else
    mode=full
    long_plan="$here/data/fleet-15min.toml"
    short_plan="$here/data/fleet-5min.toml"
    rec_plan="$here/data/recorder-10min.toml"
fi
out="$data/$mode"
mkdir -p "$out"
results="$out/results.txt"
: >"$results"
note() { echo "== $*" >&2; }
put() { echo "$1=$2" >>"$results"; }
load() { cut -d' ' -f1-3 /proc/loadavg; }

# --- tools ------------------------------------------------------------------------------
if [[ ! -x /usr/bin/time ]]; then
    note "installing GNU time"
    if command -v sudo >/dev/null && [[ $(id -u) != 0 ]]; then s=sudo; else s=; fi
    $s apt-get install -y time >/dev/null || { $s apt-get update >/dev/null && $s apt-get install -y time >/dev/null; }
fi
# timed OUTFILE CMD...: runs CMD, writes "wall user sys cpu% maxrss_kb" to OUTFILE.
timed() {
    local f="$1"
    shift
    /usr/bin/time -f '%e %U %S %P %M' -o "$f" "$@"
}
venv="$here/.venv"
if [[ ${BENCH_SKIP_PYTHON:-0} != 1 && $only_analyzer != 1 ]]; then
    if [[ ! -x "$venv/bin/python" ]]; then
        python3 -m venv "$venv"
    fi
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check mcap mcap-ros2-support numpy
fi

note "building release binaries (load $(load))"
cargo build --release --quiet -p imurig-capture -p imurig-analyze --bins
cargo build --release --quiet -p imurig-pipeline --example read_baseline
capture="$root/target/release/imurig-capture"
analyze="$root/target/release/imurig-analyze"
baseline="$root/target/release/examples/read_baseline"

# --- data set ---------------------------------------------------------------------------
# record SEED PLAN OUT: a simulated session in fast mode (skipped when OUT is newer than its
# inputs and the binary).
record() {
    local seed="$1" plan="$2" file="$3"
    if [[ -f "$file" && "$file" -nt "$plan" && "$file" -nt "$rig16" && "$file" -nt "$capture" ]]; then
        note "reusing $file"
        return
    fi
    note "recording $(basename "$file") (seed $seed, plan $(basename "$plan"), load $(load))"
    local rc=0
    "$capture" record --sim --rig "$rig16" --seed "$seed" --plan "$plan" --out "$file.tmp" \
        --no-fit >"$file.summary" 2>"$file.log" || rc=$?
    if [[ $rc != 0 ]]; then
        echo "run.sh: recording $file failed (exit $rc):" >&2
        tail -5 "$file.log" >&2
        exit 1
    fi
    mv "$file.tmp" "$file"
}
sessions=("$out/fleet16-run1.mcap" "$out/fleet16-run2.mcap")
record 1 "$long_plan" "${sessions[0]}"
record 2 "$long_plan" "${sessions[1]}"
short="$out/fleet16-short.mcap"
record 1 "$short_plan" "$short"
put dataset_files "${#sessions[@]}"
put dataset_bytes "$(stat -c %s "${sessions[@]}" | awk '{s+=$1} END {print s}')"
put long_plan_s "$("$capture" plan "$long_plan" --rig "$rig16" | sed -n 's/.*(\([0-9]*\) s)$/\1/p')"
put short_plan_s "$("$capture" plan "$short_plan" --rig "$rig16" | sed -n 's/.*(\([0-9]*\) s)$/\1/p')"

# --- analyzer against the read limit -----------------------------------------------------
note "read limit and analyzer, best of $reps (load $(load))"
"$baseline" "${sessions[@]}" >/dev/null # warm the page cache
put load_analyzer "$(load)"
for i in $(seq "$reps"); do
    timed "$out/baseline.$i.time" "$baseline" "${sessions[@]}" >"$out/baseline.$i.json"
    rm -rf "$out/fit"
    timed "$out/fit.$i.time" "$analyze" fit "${sessions[@]}" --out "$out/fit" \
        >"$out/fit.stdout" 2>"$out/fit.stderr" || {
        rc=$?
        [[ $rc == 3 ]] || { echo "run.sh: imurig-analyze fit failed ($rc)" >&2; tail "$out/fit.stderr" >&2; exit 1; }
    }
done
timed "$out/fit-long.time" "$analyze" fit "${sessions[0]}" --out "$out/fit-long" >/dev/null 2>&1 || true
timed "$out/fit-short.time" "$analyze" fit "$short" --out "$out/fit-short" >/dev/null 2>&1 || true

# --- one session on all cores (issue 18) ---------------------------------------------------
# The analyzer on one file (chunks decompressed in parallel by the reader's read-ahead)
# against the read limit on the same file (one thread: the mcap crate reads a file
# sequentially), interleaved, best of BENCH_REPS.
note "one session: read limit and analyzer, best of $reps (load $(load))"
put load_one_session "$(load)"
rm -f "$out"/one-base.*.time "$out"/one-fit.*.time
for i in $(seq "$reps"); do
    timed "$out/one-base.$i.time" "$baseline" "${sessions[0]}" >"$out/one-base.json"
    rm -rf "$out/fit-one"
    timed "$out/one-fit.$i.time" "$analyze" fit "${sessions[0]}" --out "$out/fit-one" >/dev/null 2>&1 || true
done

# --- report at fleet size (issue 18) ------------------------------------------------------
# 10,000 fit results (calibration JSONs made from the fit above by gen_results.py: the same
# 32 groups calibrated again in 313 sessions), and 1,000 for the growth of memory.
note "report over 1,000 and 10,000 fit results (load $(load))"
put load_report "$(load)"
for n in 1000 10000; do
    res="$out/results-$n"
    if [[ ! -d $res || $res -ot "$out/fit" ]]; then
        rm -rf "$res"
        python3 "$here/gen_results.py" "$out/fit" "$res" "$n" >/dev/null
    fi
    rm -rf "$out/report-$n"
    timed "$out/report-$n.time" "$analyze" report "$res" --out "$out/report-$n" --quiet \
        >"$out/report-$n.stdout" 2>"$out/report-$n.stderr" || true
done

if [[ $only_analyzer == 1 ]]; then
    put uptime "$(uptime)"
    put mode "$mode"
    python3 "$here/report.py" "$out" "$results" | tee "$out/table.md"
    exit 0
fi

# --- Python pipeline --------------------------------------------------------------------
if [[ ${BENCH_SKIP_PYTHON:-0} != 1 ]]; then
    if [[ $py_files == all ]]; then py_in=("${sessions[@]}"); else py_in=("${sessions[0]}"); fi
    note "Python pipeline on ${#py_in[@]} file(s) (load $(load)); this is the slow part"
    put load_python "$(load)"
    timed "$out/python.time" "$venv/bin/python" "$here/python_pipeline.py" "${py_in[@]}" \
        --out "$out/python-fits.json" >"$out/python.json"
    note "Python expert pipeline (raw messages, numpy bulk decode) on the same file(s) (load $(load))"
    timed "$out/python-expert.time" "$venv/bin/python" "$here/python_expert.py" "${py_in[@]}" \
        --out "$out/python-expert-fits.json" >"$out/python-expert.json"
    for i in $(seq "$reps"); do
        rm -rf "$out/fit-py"
        timed "$out/fit-py.$i.time" "$analyze" fit "${py_in[@]}" --out "$out/fit-py" >/dev/null 2>&1 || true
    done
fi

# --- simulator --------------------------------------------------------------------------
note "simulator speed, 8 IMUs at 1 kHz (load $(load))"
put load_sim "$(load)"
# The ignored test of capture/tests/sim_speed.rs, run BENCH_REPS times (it measures 60 s of
# virtual time in about a second of wall time, so one run is at the mercy of the load); the
# best wall-clock speed-up is reported, and 60 s / CPU seconds of the process as well.
sim_test="$(cargo test --release -p imurig-capture --test sim_speed --no-run 2>&1 |
    sed -n 's|.*(\(.*target/release/deps/sim_speed-[0-9a-f]*\)).*|\1|p' | tail -1)"
rm -f "$out"/sim_speed.*
for i in $(seq "$reps"); do
    timed "$out/sim_speed.$i.time" "$sim_test" --ignored --nocapture eight_imus_at_1khz \
        >"$out/sim_speed.$i.txt" 2>&1 || true
done
put sim_speedup "$(sed -n 's/.*speed-up: \([0-9.]*\)x.*/\1/p' "$out"/sim_speed.*.txt | sort -g | tail -1)"
put sim_cpu_s "$(for f in "$out"/sim_speed.*.time; do tail -1 "$f" | awk '{print $2 + $3}'; done | sort -g | head -1)"

# --- bench time -------------------------------------------------------------------------
"$capture" plan "$here/data/eleven-two-rates.toml" --rig "$rig8" >"$out/plan-eleven-two-rates.txt"
"$capture" plan eleven-position --rig "$rig8" >"$out/plan-eleven-position.txt"
put plan_two_rates_s "$(sed -n 's/.*(\([0-9]*\) s)$/\1/p' "$out/plan-eleven-two-rates.txt")"
put plan_eleven_s "$(sed -n 's/.*(\([0-9]*\) s)$/\1/p' "$out/plan-eleven-position.txt")"

# --- recorder in real time over pseudo-terminals -----------------------------------------
if [[ ${BENCH_SKIP_RECORDER:-0} != 1 ]]; then
    note "recorder in real time: 16 IMUs at 1 kHz over ptys, plan $(basename "$rec_plan") (load $(load))"
    put load_recorder "$(load)"
    rec="$out/recorder"
    rm -rf "$rec"
    mkdir -p "$rec"
    "$capture" sim-devices --rig "$rig16" >"$rec/rig-pty.toml" 2>"$rec/sim-devices.log" &
    sim_pid=$!
    trap 'kill -INT $sim_pid 2>/dev/null || true' EXIT
    for _ in $(seq 50); do
        grep -q '^\[\[imus\]\]' "$rec/rig-pty.toml" 2>/dev/null && break
        sleep 0.2
    done
    sleep 1
    rc=0
    timed "$rec/record.time" "$capture" record --rig "$rec/rig-pty.toml" --plan "$rec_plan" \
        --out "$rec/session.mcap" --no-fit >"$rec/record.out" 2>"$rec/record.err" || rc=$?
    kill -INT "$sim_pid" 2>/dev/null || true
    wait "$sim_pid" 2>/dev/null || true
    trap - EXIT
    put recorder_exit "$rc"
    # the summary table: "imu samples dropped bad sat.spin max_gap"
    put recorder_samples "$(awk '/^imu[0-9]+ +[0-9]+ +[0-9]+/ {s+=$2} END {print s+0}' "$rec/record.out")"
    put recorder_dropped "$(awk '/^imu[0-9]+ +[0-9]+ +[0-9]+/ {s+=$3} END {print s+0}' "$rec/record.out")"
    put recorder_bad "$(awk '/^imu[0-9]+ +[0-9]+ +[0-9]+/ {s+=$4} END {print s+0}' "$rec/record.out")"
    put recorder_imus "$(awk '/^imu[0-9]+ +[0-9]+ +[0-9]+/ {n++} END {print n+0}' "$rec/record.out")"
    put recorder_session_s "$(sed -n 's/.*steps, \([0-9.]*\) s of session time.*/\1/p' "$rec/record.out" | head -1)"
fi

put uptime "$(uptime)"
put mode "$mode"
python3 "$here/report.py" "$out" "$results" | tee "$out/table.md"
