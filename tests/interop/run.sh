#!/usr/bin/env bash
# Interop check: a session written by imurig-schemas must open and decode, field by field,
# with the Python `mcap` reader and `mcap-ros2-support` (the readers ROS 2 users and notebooks
# use). Then our overlapping Allan deviation must match PyPI `allantools` (`oadev`) on the same
# samples within 1 % at every tau (allan_check.py). Exits non-zero on any mismatch.
#
#   tests/interop/run.sh            (from anywhere in the repository)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="$here/.venv"

if [[ ! -x "$venv/bin/python" ]]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check mcap mcap-ros2-support \
    allantools

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

(cd "$root" && cargo run --quiet -p imurig-schemas --example write_sample_session -- \
    "$work/session.mcap" "$work/expected.json")

"$venv/bin/python" "$here/check.py" "$work/session.mcap" "$work/expected.json"

# Allan deviation: all taus fully overlapping (m_exact above the longest cluster), then the
# default streaming configuration, whose pre-averaged taus must agree within 1 % too.
for exact_max_m in 131072 4096; do
    (cd "$root" && cargo run --quiet -p imurig-core --example allan_dump -- \
        "$work/allan_samples.txt" "$work/allan_curve.json" "$exact_max_m")
    "$venv/bin/python" "$here/allan_check.py" "$work/allan_samples.txt" "$work/allan_curve.json" \
        --tol-exact 0.01 --tol-averaged 0.01
done
