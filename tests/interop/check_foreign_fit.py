#!/usr/bin/env python3
"""Check imurig's fit of the bag written by write_foreign_bag.py: the method was chosen from
the data (gravity-norm: no rig references, no labels) and printed, and the accelerometer scale
and bias are the ones the bag was made with.

Usage: check_foreign_fit.py CAL_DIR TRUTH.json FIT_STDERR.log
"""

import json
import sys
from pathlib import Path


def main():
    cal, truth_path, log_path = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
    truth = json.loads(truth_path.read_text())
    log = log_path.read_text()
    failures = []
    if "method: gravity-norm (chosen from the data" not in log:
        failures.append("the chosen method is not printed as gravity-norm")
    files = sorted(cal.glob("camera_imu_accelerometer_*.json"))
    if len(files) != 1:
        failures.append(f"expected one accelerometer calibration, got {[f.name for f in files]}")
    else:
        c = json.loads(files[0].read_text())
        if c["method"] != "gravity-norm":
            failures.append(f"method {c['method']}")
        for i in range(3):
            if abs(c["S"][i][i] - truth["scale"][i]) > 2e-3:
                failures.append(f"S[{i}][{i}] = {c['S'][i][i]}, made with {truth['scale'][i]}")
            if abs(c["b"][i] - truth["bias"][i]) > 2e-2:
                failures.append(f"b[{i}] = {c['b'][i]}, made with {truth['bias'][i]}")
    for f in failures:
        print(f"FAIL foreign fit: {f}")
    print(f"foreign fit: {0 if failures else 1} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
