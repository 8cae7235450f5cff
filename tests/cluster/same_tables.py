#!/usr/bin/env python3
"""Compare two report `tables/` directories: the same CSV files, the same rows; text fields
equal, numbers equal within a relative 1e-6 or an absolute 1e-8 (see REL_TOL, ABS_TOL).

    same_tables.py A/tables B/tables      exit 0 when equal, else 1 with the first differences
"""
import csv
import math
import os
import sys


# Far below anything the tables state (4 decimals): the pooled and leave-one-out fits sum the
# windows in another order, and a calibrated percent error near 0 is a difference of numbers
# near 1, whose last bits show as absolute differences of about 1e-9 %.
REL_TOL = 1e-6
ABS_TOL = 1e-8


def number(s):
    try:
        return float(s)
    except ValueError:
        return None


def main(a, b):
    fa = sorted(f for f in os.listdir(a) if f.endswith(".csv"))
    fb = sorted(f for f in os.listdir(b) if f.endswith(".csv"))
    if fa != fb:
        print(f"different files: {sorted(set(fa) ^ set(fb))}")
        return 1
    bad = 0
    worst = 0.0
    for name in fa:
        ra = list(csv.reader(open(os.path.join(a, name))))
        rb = list(csv.reader(open(os.path.join(b, name))))
        if len(ra) != len(rb):
            print(f"{name}: {len(ra)} vs {len(rb)} rows")
            bad += 1
            continue
        for i, (x, y) in enumerate(zip(ra, rb)):
            for j, (u, v) in enumerate(zip(x, y)):
                nu, nv = number(u), number(v)
                if nu is not None and nv is not None:
                    if math.isnan(nu) and math.isnan(nv):
                        continue
                    rel = abs(nu - nv) / max(abs(nu), abs(nv), 1e-300)
                    worst = max(worst, rel if nu != nv else 0.0)
                    if rel > REL_TOL and abs(nu - nv) > ABS_TOL:
                        bad += 1
                        if bad <= 5:
                            print(f"{name} row {i} col {j}: {u} vs {v}")
                elif u != v:
                    bad += 1
                    if bad <= 5:
                        print(f"{name} row {i} col {j}: {u!r} vs {v!r}")
    print(f"{len(fa)} tables compared, {bad} difference(s), largest relative numeric difference {worst:.1e}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
