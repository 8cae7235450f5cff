#!/usr/bin/env bash
# Open an imurig HTML report in headless Chromium (Debian's package) and check it.
# Usage: tests/browser/run.sh REPORT_DIR [CERT_DIR]
# With CERT_DIR, every calibration certificate in it is opened and printed to PDF too
# (check_certificates.py).
# Installs Chromium with apt when it is missing, and Playwright (Python) in a venv that drives
# the system Chromium (Playwright's own browser download is not used).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
report_dir="${1:?usage: run.sh REPORT_DIR}"
if [ ! -x /usr/bin/chromium ]; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q --disable-pip-version-check playwright
"$venv/bin/python" "$here/check_report.py" "$report_dir"
if [ -n "${2:-}" ]; then
  "$venv/bin/python" "$here/check_certificates.py" "$2"
fi
