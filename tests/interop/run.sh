#!/usr/bin/env bash
# Interop check: a session written by imurig-schemas must open and decode, field by field,
# with the Python `mcap` reader and `mcap-ros2-support` (the readers ROS 2 users and notebooks
# use), and with the independent `rosbags` reader as a valid ROS 2 bag (names, QoS, epoch
# times). A ROS 2 bag written by `rosbags` (not by us: sensor_msgs/msg/Imu on /camera/imu,
# static poses, no imurig metadata) must then be fitted by `imurig-analyze fit`, and every
# export format of the result must parse by its consumer's rules.
# Then our overlapping Allan deviation must match PyPI `allantools` (`oadev`) on the same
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
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check mcap mcap-ros2-support rosbags pyyaml \
    allantools

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

(cd "$root" && cargo run --quiet -p imurig-schemas --example write_sample_session -- \
    "$work/session.mcap" "$work/expected.json")

"$venv/bin/python" "$here/check.py" "$work/session.mcap" "$work/expected.json"
"$venv/bin/python" "$here/check_rosbags.py" "$work/session.mcap" "$work/expected.json"

# Someone else's bag: a rosbag2 directory (metadata.yaml + MCAP) written by rosbags.
"$venv/bin/python" "$here/write_foreign_bag.py" "$work/foreign_bag" "$work/foreign_truth.json"
(cd "$root" && cargo build --quiet -p imurig-analyze)
"$root/target/debug/imurig-analyze" fit "$work/foreign_bag" --topic /camera/imu \
    --out "$work/foreign_cal" 2>"$work/foreign_fit.log" || {
    cat "$work/foreign_fit.log" >&2
    echo "FAIL imurig-analyze fit on the rosbags bag" >&2
    exit 1
}
"$venv/bin/python" "$here/check_foreign_fit.py" "$work/foreign_cal" "$work/foreign_truth.json" \
    "$work/foreign_fit.log"

# Every export format of those calibrations, parsed by its consumer's rules.
"$venv/bin/python" "$here/check_exports.py" "$root/target/debug/imurig-analyze" \
    "$work/foreign_cal" "$work/exports"

# Allan deviation: all taus fully overlapping (m_exact above the longest cluster), then the
# default streaming configuration, whose pre-averaged taus must agree within 1 % too.
for exact_max_m in 131072 4096; do
    (cd "$root" && cargo run --quiet -p imurig-core --example allan_dump -- \
        "$work/allan_samples.txt" "$work/allan_curve.json" "$exact_max_m")
    "$venv/bin/python" "$here/allan_check.py" "$work/allan_samples.txt" "$work/allan_curve.json" \
        --tol-exact 0.01 --tol-averaged 0.01
done
