#!/usr/bin/env python3
"""Writes N fit results (calibration JSONs of `imurig-analyze fit`) for the report benchmark.

    gen_results.py FIT_DIR OUT_DIR [N]

FIT_DIR is a `fit` output directory; its calibration JSONs (`<sensor>_<instrument>_<range>.json`)
are the templates. OUT_DIR receives N files (default 10000): template k % T of "session"
k // T, the session id replaced and S and b moved by a few ppm (deterministic), as if the
same sensors were calibrated again in N / T sessions: T groups, N / T calibrations each.
"""
import json
import os
import sys


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    src, out = sys.argv[1], sys.argv[2]
    n = int(sys.argv[3]) if len(sys.argv) == 4 else 10000
    names = sorted(
        f for f in os.listdir(src) if f.endswith(".json") and f != "summary.json"
    )
    templates = []
    for f in names:
        with open(os.path.join(src, f)) as fh:
            cal = json.load(fh)
        if "convention" in cal:
            templates.append((f[: -len(".json")], cal))
    if not templates:
        sys.exit(f"gen_results.py: no calibration JSON in {src}")
    os.makedirs(out, exist_ok=True)
    for k in range(n):
        stem, cal = templates[k % len(templates)]
        session = k // len(templates)
        c = json.loads(json.dumps(cal))
        c["sessions"] = [f"fleet-{session:05d}"]
        d = ((session * 7919) % 1000 - 500) * 1e-8
        c["S"] = [[v + d for v in row] for row in c["S"]]
        c["b"] = [v - d for v in c["b"]]
        with open(os.path.join(out, f"s{session:05d}_{stem}.json"), "w") as fh:
            json.dump(c, fh)
    print(f"{n} results ({len(templates)} groups) in {out}")


if __name__ == "__main__":
    main()
