#!/usr/bin/env python3
"""Run `imurig-analyze export --format X` to stdout for every format and every calibration in
CAL_DIR, and parse each output by its consumer's rules:

  ros        YAML (imu_calib reads SM: 9 numbers, bias: 3 numbers)
  c-header   compiled by the C compiler (cc -fsyntax-only), when one is installed
  px4        QGroundControl parameter lines: 5 tab-separated fields, type 9, known names
  ardupilot  Mission Planner NAME,VALUE lines ('#' comments); INS_GYR_CAL,0 for a gyroscope
  json       exactly one JSON document (the calibration)
  kalibr     yaml.safe_load (Kalibr's loader): the six keys, values = the noise file's
             largest axis within rounding
  openvins   OpenCV-style %YAML:1.0 file: after the directive, YAML with imu0 and its keys

The noise file (`imurig.noise/1`, docs/NOISE.md) is written here in the documented format
(the `noise` command that produces it is not part of this check).

Usage: check_exports.py IMURIG_ANALYZE CAL_DIR WORK_DIR
"""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

NOISE_AXES = {
    "accel": {"x": (1.1e-3, 2.0e-5), "y": (1.3e-3, 2.5e-5), "z": (1.2e-3, 2.2e-5)},
    "gyro": {"x": (1.7e-4, 1.9e-6), "y": (1.6e-4, 2.1e-6), "z": (1.5e-4, 1.8e-6)},
}


def noise_file(sensor, path):
    entries = []
    for instrument, axes in NOISE_AXES.items():
        entries.append(
            {
                "sensor": sensor,
                "instrument": instrument,
                "range": 0.0,
                "sample_rate_hz": 200.0,
                "duration_s": 3600.0,
                "axes": {
                    a: {
                        "N": {"value": n, "std": n / 100},
                        "B": None,
                        "K": {"value": k, "std": k / 10},
                        "R": None,
                        "Q": None,
                        "tau_c_s": None,
                    }
                    for a, (n, k) in axes.items()
                },
            }
        )
    doc = {
        "format": "imurig.noise/1",
        "density_convention": "two-sided",
        "units": {"accel": "m/s^2", "gyro": "rad/s"},
        "source": "allan",
        "entries": entries,
    }
    path.write_text(json.dumps(doc, indent=1))


def parse_ros(text, cal, _):
    # imu_calib reads the lists with yaml-cpp as<double>: integers such as 0 are numbers too.
    d = yaml.safe_load(text)
    number = (int, float)
    assert len(d["SM"]) == 9 and all(isinstance(x, number) for x in d["SM"]), d
    assert len(d["bias"]) == 3 and all(isinstance(x, number) for x in d["bias"]), d


def parse_c_header(text, cal, work):
    cc = shutil.which("cc")
    if cc is None:
        return "skipped (no C compiler)"
    src = work / "cal_check.c"
    src.write_text(text + "\nint main(void) { return 0; }\n")
    subprocess.run([cc, "-fsyntax-only", "-Wall", "-Werror", str(src)], check=True)
    return None


def parse_px4(text, cal, _):
    rows = [l for l in text.splitlines() if l and not l.startswith("#")]
    assert rows, text
    for r in rows:
        f = r.split("\t")
        assert len(f) == 5 and f[0] == "1" and f[1] == "1" and f[4] == "9", r
        assert re.fullmatch(r"CAL_(ACC|GYRO)0_[XYZ](OFF|SCALE)", f[2]), r
        float(f[3])


def parse_ardupilot(text, cal, _):
    params = {}
    for l in text.splitlines():
        if not l or l.startswith("#"):
            continue
        name, value = l.split(",")
        assert re.fullmatch(r"[A-Z0-9_]+", name), l
        params[name] = float(value)
    if cal["instrument"] == "gyroscope":
        assert params.get("INS_GYR_CAL") == 0.0, params
        assert {"INS_GYROFFS_X", "INS_GYROFFS_Y", "INS_GYROFFS_Z"} <= set(params), params
    else:
        assert {"INS_ACCOFFS_X", "INS_ACCSCAL_Z"} <= set(params), params


def parse_json(text, cal, _):
    doc = json.loads(text)  # raises on two concatenated documents
    assert doc["sensor_id"] == cal["sensor_id"], doc
    for row_d, row_c in zip(doc["S"], cal["S"]):
        for x, y in zip(row_d, row_c):
            assert abs(x - y) <= 1e-12 * max(1.0, abs(y)), (x, y)


def largest(instrument, i):
    return max(v[i] for v in NOISE_AXES[instrument].values())


def check_noise_values(d):
    for key, instrument, i in [
        ("accelerometer_noise_density", "accel", 0),
        ("accelerometer_random_walk", "accel", 1),
        ("gyroscope_noise_density", "gyro", 0),
        ("gyroscope_random_walk", "gyro", 1),
    ]:
        want = largest(instrument, i)
        assert abs(float(d[key]) - want) <= 1e-9 * want, (key, d[key], want)
    assert float(d["update_rate"]) == 200.0, d
    assert d["rostopic"].startswith("/imu/"), d


def parse_kalibr(text, cal, _):
    check_noise_values(yaml.safe_load(text))


def parse_openvins(text, cal, _):
    first, rest = text.split("\n", 1)
    assert first == "%YAML:1.0", first
    d = yaml.safe_load(rest)["imu0"]
    check_noise_values(d)
    for k in ["T_i_b", "Tw", "R_IMUtoGYRO", "Ta", "R_IMUtoACC", "Tg"]:
        assert isinstance(d[k], list), k
    assert d["model"] == "kalibr" and float(d["time_offset"]) == 0.0, d


FORMATS = {
    "ros": parse_ros,
    "c-header": parse_c_header,
    "px4": parse_px4,
    "ardupilot": parse_ardupilot,
    "json": parse_json,
    "kalibr": parse_kalibr,
    "openvins": parse_openvins,
}


def main():
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    exe, cal_dir, work = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
    work.mkdir(parents=True, exist_ok=True)
    cals = sorted(p for p in cal_dir.glob("*.json") if p.name != "summary.json")
    passed, failures = 0, []
    for cal_path in cals:
        cal = json.loads(cal_path.read_text())
        noise = work / f"{cal['sensor_id']}_noise.json"
        noise_file(cal["sensor_id"], noise)
        for fmt, parse in FORMATS.items():
            name = f"{cal_path.name} --format {fmt}"
            run = subprocess.run(
                [exe, "export", str(cal_path), "--format", fmt, "--noise", str(noise)],
                capture_output=True,
                text=True,
            )
            if run.returncode != 0:
                failures.append(f"{name}: exit {run.returncode}: {run.stderr.strip()}")
                continue
            try:
                note = parse(run.stdout, cal, work)
            except Exception as e:  # noqa: BLE001 - any parse failure is a failed check
                failures.append(f"{name}: {type(e).__name__}: {e}")
                continue
            if note:
                print(f"{name}: {note}")
            passed += 1
    if not cals:
        failures.append(f"no calibration JSON in {cal_dir}")
    for f in failures:
        print(f"FAIL {f}")
    print(f"exports: {passed} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
