"""Our overlapping Allan deviation against allantools.oadev on the same samples.

    allan_check.py SAMPLES.txt CURVE.json [--tol-exact 0.01] [--tol-averaged T]

CURVE.json is written by `cargo run -p imurig-core --example allan_dump`. allantools gets our
cluster sizes as taus (m / rate, data_type="freq"), so both compute the same taus. Every
fully overlapping point must agree within --tol-exact (relative); the pre-averaged points
(exact = false, see docs/NOISE.md) within --tol-averaged when given, else they are only
reported. Exits non-zero on any failure.
"""

import argparse
import json
import sys

import allantools
import numpy as np


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("samples")
    ap.add_argument("curve")
    ap.add_argument("--tol-exact", type=float, default=0.01)
    ap.add_argument("--tol-averaged", type=float, default=None)
    a = ap.parse_args()
    y = np.loadtxt(a.samples)
    with open(a.curve) as f:
        curve = json.load(f)
    rate = float(curve["rate_hz"])
    pts = curve["points"]
    if len(y) != curve["n"] or not pts:
        print(f"expected {curve['n']} samples and some points, got {len(y)} and {len(pts)}")
        return 1
    taus = np.array([p["m"] / rate for p in pts])
    t, adev, _err, _n = allantools.oadev(y, rate=rate, data_type="freq", taus=taus)
    theirs = {int(round(tt * rate)): d for tt, d in zip(t, adev)}
    failures = 0
    worst = {True: 0.0, False: 0.0}
    for p in pts:
        m = int(p["m"])
        if m not in theirs:
            print(f"m={m}: allantools returned no point for tau {m / rate}")
            failures += 1
            continue
        rel = abs(p["adev"] / theirs[m] - 1.0)
        exact = bool(p["exact"])
        worst[exact] = max(worst[exact], rel)
        tol = a.tol_exact if exact else a.tol_averaged
        ok = tol is None or rel <= tol
        print(f"m={m:>7} tau={m / rate:>10.2f} s  ours={p['adev']:.9e}  allantools={theirs[m]:.9e}"
              f"  rel={rel:.2e}  {'exact' if exact else 'pre-averaged'}{'' if ok else '  FAIL'}")
        failures += 0 if ok else 1
    print(f"max relative difference: exact {worst[True]:.3e}, pre-averaged {worst[False]:.3e}")
    if failures:
        print(f"{failures} point(s) outside the tolerance")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
