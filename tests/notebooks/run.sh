#!/usr/bin/env bash
# Execute every notebook in notebooks/ with nbclient on an imurig-demo output directory, so the
# notebooks shipped to users are known to run. Fails when a cell raises.
#
#   tests/notebooks/run.sh [DEMO_DIR]     (default: out/demo, as the README's demo writes it)
#
# Installs what the notebooks need in a venv next to this script (PyPI: nbclient, nbformat,
# ipykernel, pandas, matplotlib, numpy, mcap, mcap-ros2-support). Plots use the Agg backend.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
demo_dir="$(cd "${1:-$root/out/demo}" && pwd)"
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q --disable-pip-version-check \
  nbclient nbformat ipykernel pandas matplotlib numpy mcap mcap-ros2-support
"$venv/bin/python" -m ipykernel install --prefix "$venv" --name python3 >/dev/null
export JUPYTER_PATH="$venv/share/jupyter"
export MPLBACKEND=Agg
export IMURIG_SESSION_DIR="$demo_dir"
"$venv/bin/python" "$here/run_notebooks.py" "$root/notebooks"
