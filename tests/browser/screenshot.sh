#!/usr/bin/env bash
# Regenerate docs/report_first_screen.png, the README's picture of the report's first screen
# (1280x900, headless Chromium), from a demo report:
#
#   cargo run --release -p imurig-demo -- --out out/demo
#   bash tests/browser/screenshot.sh [REPORT_DIR]      (default out/demo/report)
#
# It runs the browser check (tests/browser/run.sh), which writes REPORT_DIR/report_screenshot.png,
# and copies that file into docs/.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
report_dir="${1:-$root/out/demo/report}"
bash "$here/run.sh" "$report_dir"
cp "$report_dir/report_screenshot.png" "$root/docs/report_first_screen.png"
echo "wrote $root/docs/report_first_screen.png"
