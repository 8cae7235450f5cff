#!/usr/bin/env bash
# Build the fuzz targets with libFuzzer's coverage instrumentation (stable toolchain, no
# cargo-fuzz needed) and run each for a bounded time.
#
#   fuzz/run.sh                      all targets, FUZZ_SECONDS (default 30) each
#   fuzz/run.sh irf1_decode ...      only these
#   FUZZ_SECONDS=300 fuzz/run.sh csv_import
#   FUZZ_RUNS=200000 FUZZ_SEED=1 fuzz/run.sh   a fixed number of inputs from a fixed seed:
#                                    the same inputs every time (what CI runs, so a CI
#                                    failure is reproducible and not a matter of luck)
#
# Seeds come from corpus/<target>/, a dictionary from dict/<target>.dict when there is one.
# Per target it prints the inputs tried (libFuzzer's stat::number_of_executed_units), the
# executions per second, the corpus size and the peak RSS. Memory is bounded at 512 MB
# (-rss_limit_mb), one input at 10 s (-timeout). Exit status 1 when any
# target crashed, panicked, ran out of memory or timed out; the input that did it is kept
# under fuzz/artifacts/<target>/ and its path printed.
set -euo pipefail
cd "$(dirname "$0")"

seconds=${FUZZ_SECONDS:-30}
runs=${FUZZ_RUNS:-}
seed=${FUZZ_SEED:-0}  # libFuzzer: 0 picks a seed from the clock
if [ -n "$runs" ]; then budget=(-runs="$runs"); what="$runs inputs, seed $seed"; else
  budget=(-max_total_time="$seconds"); what="$seconds s"; fi
all=(irf1_decode faulhaber_reply inclinometer_parse csv_import session_reader)
if [ $# -gt 0 ]; then targets=("$@"); else targets=("${all[@]}"); fi

max_len() {
  case $1 in
    irf1_decode) echo 4096 ;;
    faulhaber_reply) echo 1024 ;;
    inclinometer_parse) echo 512 ;;
    csv_import) echo 4096 ;;
    session_reader) echo 16384 ;;
    *) echo "unknown target $1 (known: ${all[*]})" >&2; exit 2 ;;
  esac
}
for t in "${targets[@]}"; do max_len "$t" >/dev/null; done

# The flags cargo-fuzz passes for `--sanitizer none`, all of them stable: SanitizerCoverage
# (inline 8-bit counters, PC table, comparison tracing, stack depth) for libFuzzer, no branch
# folding (more edges to tell apart), `cfg(fuzzing)`, debug assertions; and overflow checks. An explicit --target keeps them off build scripts and
# proc macros (which would otherwise fail to link without libFuzzer).
triple=$(rustc -vV | sed -n 's/^host: //p')
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares -Cllvm-args=-sanitizer-coverage-stack-depth \
-Cllvm-args=-simplifycfg-branch-fold-threshold=0 --cfg fuzzing -Cdebug-assertions -Coverflow-checks"
bins=()
for t in "${targets[@]}"; do bins+=(--bin "$t"); done
build_start=$(date +%s)
cargo build --release --locked --target "$triple" "${bins[@]}"
echo "fuzz build: $(( $(date +%s) - build_start )) s"

mkdir -p work
bin_dir="target/$triple/release"
# csv_import and session_reader write a file per input: keep those in memory when possible.
if [ -d /dev/shm ] && [ -w /dev/shm ]; then tmp_base=/dev/shm; else tmp_base="$PWD/work"; fi
failed=0
summary=()
for t in "${targets[@]}"; do
  work="work/$t"
  tmp=$(mktemp -d "$tmp_base/imurig-fuzz-$t.XXXXXX")
  mkdir -p "$work/corpus" "artifacts/$t"
  log="$work/log"
  echo "fuzz: $t for $what (max_len $(max_len "$t"))"
  dict=()
  if [ -f "dict/$t.dict" ]; then dict=(-dict="dict/$t.dict"); fi
  rc=0
  # New inputs go to work/<target>/corpus (the first directory); corpus/<target> holds the
  # committed seeds and is only read.
  TMPDIR="$tmp" "$bin_dir/$t" \
    "${budget[@]}" -seed="$seed" -max_len="$(max_len "$t")" \
    -rss_limit_mb=512 -malloc_limit_mb=512 -timeout=10 \
    -print_final_stats=1 -artifact_prefix="artifacts/$t/" "${dict[@]}" \
    "$work/corpus" "corpus/$t" >"$log" 2>&1 || rc=$?
  rm -rf "$tmp"
  stat() { sed -n "s/^stat::$1: *//p" "$log" | tail -n 1; }
  units=$(stat number_of_executed_units)
  line=$(printf '%-20s inputs tried %10s  exec/s %7s  corpus +%-5s peak RSS %4s MB' \
    "$t" "${units:-?}" "$(stat average_exec_per_sec)" "$(stat new_units_added)" "$(stat peak_rss_mb)")
  if [ "$rc" -ne 0 ]; then
    failed=1
    line="$line  FAILED (exit $rc)"
    echo "---- $t: libFuzzer exited $rc; end of its log ($log):"
    grep -v '^#[0-9]' "$log" | tail -n 40
    artifact=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -n 1)
    if [ -n "$artifact" ]; then
      echo "---- input kept as fuzz/$artifact"
      echo "---- reproduce: fuzz/$bin_dir/$t fuzz/$artifact"
      line="$line  input fuzz/$artifact"
    fi
  fi
  echo "$line"
  summary+=("$line")
done

echo
echo "fuzz summary ($what per target):"
printf '  %s\n' "${summary[@]}"
exit "$failed"
