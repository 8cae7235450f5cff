#!/usr/bin/env python3
"""Prints the benchmark table of benches/run.sh from the files it wrote (standard library only).

    report.py OUT_DIR RESULTS_TXT
"""

import glob
import json
import os
import sys


def read_time(path):
    """/usr/bin/time -f '%e %U %S %P %M' -> dict (None when missing)."""
    try:
        with open(path) as f:
            last = [line for line in f if line.strip()][-1].split()
    except (OSError, IndexError):
        return None
    wall, user, sys_, cpu, rss = last[:5]
    return {"wall": float(wall), "user": float(user), "sys": float(sys_),
            "cpu": float(cpu.rstrip("%")), "rss_mb": int(rss) / 1024}


def best(paths):
    """The run with the smallest wall time, and the largest max RSS over all runs."""
    runs = [t for t in (read_time(p) for p in sorted(paths)) if t]
    if not runs:
        return None
    b = dict(min(runs, key=lambda t: t["wall"]))
    b["rss_max_mb"] = max(t["rss_mb"] for t in runs)
    b["n"] = len(runs)
    return b


def median_cpu(paths):
    """Median of user + sys seconds over the runs."""
    v = sorted(t["user"] + t["sys"] for t in (read_time(p) for p in paths) if t)
    return v[len(v) // 2] if v else float("nan")


def fit_agreement(py_json, fit_dir):
    """Largest |S_python - S_imurig| and |b_python - b_imurig| over the fits both made."""
    try:
        py = json.load(open(py_json))
    except OSError:
        return None
    ds = db = 0.0
    n = 0
    for key, v in py.items():
        sid, inst, rng = key.split("/")
        path = os.path.join(fit_dir, f"{sid}_{inst}_{rng}.json")
        if not os.path.exists(path):
            continue
        rs = json.load(open(path))
        n += 1
        ds = max(ds, max(abs(a - b) for ra, rb in zip(v["S"], rs["S"]) for a, b in zip(ra, rb)))
        db = max(db, max(abs(a - b) for a, b in zip(v["b"], rs["b"])))
    return n, ds, db


def main():
    out, results = sys.argv[1], sys.argv[2]
    r = {}
    for line in open(results):
        if "=" in line:
            k, v = line.rstrip("\n").split("=", 1)
            r[k] = v
    rows = []
    notes = []

    def row(figure, value, target, met):
        rows.append((figure, value, target, "yes" if met is True else "no" if met is False else "n/a"))

    # analyzer against the read limit
    base = best(glob.glob(f"{out}/baseline.*.time"))
    fit = best(glob.glob(f"{out}/fit.[0-9]*.time"))
    bj = None
    for p in sorted(glob.glob(f"{out}/baseline.*.json")):
        try:
            bj = json.load(open(p))
        except (OSError, ValueError):
            pass
    files = int(r.get("dataset_files", 0))
    gb = int(r.get("dataset_bytes", 0)) / 1e9
    minutes = int(r.get("long_plan_s", 0)) / 60
    if base and fit and bj:
        msgs = bj["messages"]
        base_rate = msgs / base["wall"] / 1e6
        fit_rate = msgs / fit["wall"] / 1e6
        ratio = fit_rate / base_rate
        row("data set", f"{files} sessions x 16 IMUs at 1 kHz, {minutes:.1f} min each (planned); "
            f"{msgs / 1e6:.1f} M messages, {gb:.2f} GB", ">= 16 sensors, 15-min sessions",
            minutes >= 14.9 or None)
        row("read limit (mcap crate: read + decompress, files in parallel)",
            f"{base['wall']:.2f} s = {base_rate:.2f} M msg/s ({base['cpu']:.0f}% CPU)", "", None)
        row("analyzer end to end (`imurig-analyze fit`, all files)",
            f"{fit['wall']:.2f} s = {fit_rate:.2f} M msg/s", "", None)
        row("analyzer / read limit throughput (best wall times)", f"{100 * ratio:.0f} %", ">= 90 %",
            ratio >= 0.90)
        # CPU seconds per run (median); on this VM they also grow with the load.
        cpu_b = median_cpu(glob.glob(f"{out}/baseline.*.time"))
        cpu_f = median_cpu(glob.glob(f"{out}/fit.[0-9]*.time"))
        row("read limit / analyzer CPU time (user+sys, median of runs)",
            f"{cpu_b:.2f} s / {cpu_f:.2f} s = {100 * cpu_b / cpu_f:.0f} %", ">= 90 %",
            cpu_b / cpu_f >= 0.90)
        row("analyzer peak memory (max RSS, all files)", f"{fit['rss_max_mb']:.1f} MB", "< 100 MB",
            fit["rss_max_mb"] < 100)
        row("analyzer CPU (all files)", f"{fit['cpu']:.0f} % (of 200 % on 2 cores)",
            "both cores busy (~200 %)", fit["cpu"] >= 170)
    long = read_time(f"{out}/fit-long.time")
    short = read_time(f"{out}/fit-short.time")
    if long and short:
        s_min = int(r.get("short_plan_s", 0)) / 60
        growth = long["rss_mb"] / short["rss_mb"]
        row(f"analyzer max RSS, one session: {s_min:.1f} min vs {minutes:.1f} min",
            f"{short['rss_mb']:.1f} MB vs {long['rss_mb']:.1f} MB (x{growth:.2f})",
            "independent of length", abs(growth - 1) < 0.15)
    # one session on all cores
    one_b = best(glob.glob(f"{out}/one-base.*.time"))
    one_f = best(glob.glob(f"{out}/one-fit.*.time"))
    if one_b and one_f:
        cpu_b = median_cpu(glob.glob(f"{out}/one-base.*.time"))
        cpu_f = median_cpu(glob.glob(f"{out}/one-fit.*.time"))
        row("one session: read limit (one thread) vs analyzer, best wall",
            f"{one_b['wall']:.2f} s vs {one_f['wall']:.2f} s = {100 * one_b['wall'] / one_f['wall']:.0f} %",
            ">= 90 %", one_b["wall"] / one_f["wall"] >= 0.90)
        row("one session: read limit / analyzer CPU time (user+sys, median)",
            f"{cpu_b:.2f} s / {cpu_f:.2f} s = {100 * cpu_b / cpu_f:.0f} %", ">= 90 %",
            cpu_b / cpu_f >= 0.90)
        row("one session: analyzer CPU (best-wall run)", f"{one_f['cpu']:.0f} % (of 200 % on 2 cores)",
            ">= 180 %", one_f["cpu"] >= 180)
        row("one session: analyzer max RSS", f"{one_f['rss_max_mb']:.1f} MB", "< 100 MB",
            one_f["rss_max_mb"] < 100)
    # report at fleet size
    rep_1k = read_time(f"{out}/report-1000.time")
    rep_10k = read_time(f"{out}/report-10000.time")
    if rep_10k:
        row("report over 10,000 fit results (32 groups x 313 sessions)",
            f"{rep_10k['wall']:.2f} s ({rep_10k['cpu']:.0f}% CPU), max RSS {rep_10k['rss_mb']:.0f} MB",
            "", None)
    if rep_1k and rep_10k:
        growth = rep_10k["rss_mb"] / rep_1k["rss_mb"]
        row("report max RSS, 1,000 vs 10,000 fit results",
            f"{rep_1k['rss_mb']:.0f} MB vs {rep_10k['rss_mb']:.0f} MB (x{growth:.1f})",
            "bounded (independent of the count)", abs(growth - 1) < 0.15)
    # Python pipeline
    try:
        pj = json.load(open(f"{out}/python.json"))
    except (OSError, ValueError):
        pj = None
    py_t = read_time(f"{out}/python.time")
    fit_py = best(glob.glob(f"{out}/fit-py.*.time"))
    if pj and py_t and fit_py:
        speedup = py_t["wall"] / fit_py["wall"]
        row(f"Python pipeline (mcap + mcap-ros2-support + numpy), {pj['files']} file(s)",
            f"{py_t['wall']:.1f} s ({pj['messages'] / py_t['wall'] / 1e3:.1f} k msg/s decoded, "
            f"{py_t['cpu']:.0f}% CPU, {py_t['rss_mb']:.0f} MB)", "", None)
        row("imurig on the same file(s)", f"{fit_py['wall']:.2f} s ({fit_py['cpu']:.0f}% CPU)", "", None)
        row("imurig speed-up over Python", f"{speedup:.0f}x", ">= 20x", speedup >= 20)
        ex_t = read_time(f"{out}/python-expert.time")
        if ex_t:
            ex_speedup = ex_t["wall"] / fit_py["wall"]
            row("Python expert pipeline (raw messages, numpy bulk decode, vectorized windows)",
                f"{ex_t['wall']:.1f} s ({py_t['wall'] / ex_t['wall']:.1f}x the idiomatic one, "
                f"{ex_t['cpu']:.0f}% CPU, {ex_t['rss_mb']:.0f} MB)", "", None)
            row("imurig speed-up over the expert Python pipeline", f"{ex_speedup:.0f}x", ">= 50x",
                ex_speedup >= 50)
            ex_agree = fit_agreement(f"{out}/python-expert-fits.json", f"{out}/fit-py")
            if ex_agree:
                n, ds, db = ex_agree
                notes.append(f"expert Python and imurig fits agree on {n} fits: max |dS| = {ds:.1e}, "
                             f"max |db| = {db:.1e}")
        agree = fit_agreement(f"{out}/python-fits.json", f"{out}/fit-py")
        if agree:
            n, ds, db = agree
            notes.append(f"Python and imurig fits agree on {n} fits: max |dS| = {ds:.1e}, "
                         f"max |db| = {db:.1e} (Python is unweighted, imurig weighted)")
    # simulator
    sp = r.get("sim_speedup", "")
    if sp:
        cpu = r.get("sim_cpu_s")
        by_cpu = f"; 60 s / {float(cpu):.2f} CPU s = {60 / float(cpu):.0f}x" if cpu else ""
        row("simulator fast mode, 8 IMUs at 1 kHz + drives + inclinometers (best of runs)",
            f"{float(sp):.0f}x real time{by_cpu}", ">= 200x", float(sp) >= 200)
    # recorder
    rt = read_time(f"{out}/recorder/record.time")
    if rt and "recorder_samples" in r:
        cpu = 100 * (rt["user"] + rt["sys"]) / rt["wall"]
        dropped = int(r["recorder_dropped"])
        row(f"recorder in real time over ptys: {r.get('recorder_imus')} IMUs at 1 kHz, "
            f"{float(r.get('recorder_session_s') or 0):.0f} s session",
            f"{int(r['recorder_samples']) / 1e6:.2f} M samples, {dropped} dropped, "
            f"{r.get('recorder_bad', '?')} bad frames", "0 dropped", dropped == 0)
        row("recorder CPU (user+sys / wall, recorder process)", f"{cpu:.1f} % of one core",
            "< 30 %", cpu < 30)
        if r.get("recorder_exit") not in ("0", None):
            notes.append(f"recorder exit code {r['recorder_exit']} (see recorder/record.err)")
    # bench time
    two = r.get("plan_two_rates_s")
    if two:
        t = int(two) / 60
        row("bench time, 8-IMU fixture: eleven-position + spins at two rates (planner)",
            f"{t:.1f} min", "thesis: 8 x 15 = 120 min", t < 120)
        row("bench time per sensor", f"{t / 8:.2f} min", "thesis: 15 min", None)
        notes.append(f"speed-up over the thesis bench time: {120 / t:.0f}x "
                     f"(built-in eleven-position, one spin rate: {int(r['plan_eleven_s']) / 60:.1f} min)")

    print(f"imurig benchmarks ({r.get('mode')} run)\n")
    print("| figure | value | target | met |")
    print("|---|---|---|---|")
    for f, v, t, m in rows:
        print(f"| {f} | {v} | {t} | {m} |")
    print()
    for k in ("load_analyzer", "load_one_session", "load_report", "load_python", "load_sim",
              "load_recorder"):
        if k in r:
            notes.append(f"load average (1/5/15 min) at {k[5:]}: {r[k]}")
    notes.append(f"machine: {os.cpu_count()} CPUs; {r.get('uptime', '').strip()}")
    for n in notes:
        print(f"- {n}")


if __name__ == "__main__":
    main()
