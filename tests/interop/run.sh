#!/usr/bin/env bash
# Interop check: a session written by imurig-schemas must open and decode, field by field,
# with the Python `mcap` reader and `mcap-ros2-support` (the readers ROS 2 users and notebooks
# use). Exits non-zero on any mismatch.
#
#   tests/interop/run.sh            (from anywhere in the repository)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="$here/.venv"

if [[ ! -x "$venv/bin/python" ]]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check mcap mcap-ros2-support

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

(cd "$root" && cargo run --quiet -p imurig-schemas --example write_sample_session -- \
    "$work/session.mcap" "$work/expected.json")

"$venv/bin/python" "$here/check.py" "$work/session.mcap" "$work/expected.json"
