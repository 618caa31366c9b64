"""The current diagnosis on the test bench (a scooter that is not the model).

Runs ``freqscoot.diagnosis.diagnose`` on bench runs with no named effect and with each
named effect, grades them (:mod:`freqscoot.testbench.grading`) and prints

1. the issue's table: cause × hit rate × runs with a false narrow finding × median
   frequency error × median gain × median diagnosis CPU time;
2. detection and gain against effect size: per cause, the same over size scales s;
3. the bench's own run time for a 120 s, 2 kHz, four-channel run (``--time-bench``).

Usage::

    python benchmarks/bench_testbench.py --seeds 5 --duration 60 --fs 1000 \\
        [--causes unmodelled_mode,...] [--scales 0.25,0.5,1] [--json OUT.json] [--time-bench]

The seeds of the effect runs are ``1000·k + i`` (k the cause's index), of the clean runs
``i``, so every table row is a fresh set of scooters.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from freqscoot.diagnosis import diagnose  # noqa: E402
from freqscoot.testbench import EFFECTS, bench_run  # noqa: E402
from freqscoot.testbench.grading import grade  # noqa: E402


def one(seed, cause, scale, args):
    b = bench_run(seed, () if cause is None else (cause,), None if scale is None else scale,
                  duration_s=args.duration, fs=args.fs, speed_kmh=args.speed, tire_pressure_bar=args.pressure,
                  triaxial=args.triaxial)
    t0 = time.process_time()
    d = diagnose(b.run, b.config).to_dict()
    dt = time.process_time() - t0              # CPU time: the machine may be shared
    g = grade(b.truth, d)
    g["time_s"] = dt
    g["seed"] = seed
    g["findings"] = [(f["cause"], f.get("frequency_hz")) for f in d["findings"]]
    return g


def summarise(label, graded):
    med = lambda xs: float(np.median(xs)) if xs else None  # noqa: E731
    rows = [g["named"][0] for g in graded if g["named"]]
    return {"cause": label, "n": len(graded),
            "hit_rate": float(np.mean([r["hit"] for r in rows])) if rows else
            float(np.mean([not g["findings"] for g in graded])),
            "false_narrow_runs": int(sum(bool(g["false_narrow"]) for g in graded)),
            "extra_findings_runs": int(sum(bool(g["extra_findings"]) for g in graded)),
            "median_frequency_error_pct": med([100 * r["frequency_error"] for r in rows
                                               if r["frequency_error"] is not None]),
            "median_gain_db": med([r["gain_db"] for r in rows if r["gain_db"] is not None]) if rows
            else med([g["gain_db"] for g in graded if g["gain_db"] is not None]),
            "median_time_s": med([g["time_s"] for g in graded]),
            "false_narrow_causes": sorted({c for g in graded for c in g["false_narrow"]})}


def fmt(x, spec):
    return "–" if x is None else format(x, spec)


def table(summaries, first="cause"):
    out = [f"| {first} | runs | hit rate | runs with false narrow finding | median freq. error [%] | "
           "median gain [dB] | median CPU time [s] | false narrow causes |", "|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        out.append(f"| {s['cause']} | {s['n']} | {s['hit_rate']:.0%} | {s['false_narrow_runs']}/{s['n']} | "
                   f"{fmt(s['median_frequency_error_pct'], '.1f')} | {fmt(s['median_gain_db'], '.2f')} | "
                   f"{fmt(s['median_time_s'], '.1f')} | {', '.join(s['false_narrow_causes']) or '–'} |")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--fs", type=float, default=1000.0)
    ap.add_argument("--speed", type=float, default=23.0)
    ap.add_argument("--pressure", type=float, default=2.5)
    ap.add_argument("--triaxial", action="store_true")
    ap.add_argument("--causes", default=",".join(EFFECTS))
    ap.add_argument("--scales", default="", help="size scales for the detection-vs-size table, e.g. 0.25,0.5,1")
    ap.add_argument("--curve-seeds", type=int, default=3)
    ap.add_argument("--json", default=None)
    ap.add_argument("--time-bench", action="store_true", help="time bench_run for 120 s at 2 kHz (3 runs)")
    args = ap.parse_args(argv)
    causes = [c for c in args.causes.split(",") if c]
    result = {"args": vars(args)}

    if args.time_bench:
        bench_run(0, duration_s=10, fs=1000)                       # warm-up (imports, caches)
        ts, cpu = [], []
        for s in range(3):
            t0, c0 = time.perf_counter(), time.process_time()
            bench_run(s, duration_s=120.0, fs=2000.0)
            ts.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        t0, c0 = time.perf_counter(), time.process_time()
        bench_run(0, ("periodic_excitation", "orientation_leak"), duration_s=120.0, fs=2000.0, triaxial=True, gyro=True)
        t_all, c_all = time.perf_counter() - t0, time.process_time() - c0
        # CPU time is what the run costs; wall time also holds waiting on a shared machine.
        print(f"bench_run 120 s / 2 kHz / 4 channels: wall {', '.join(f'{t:.2f}' for t in ts)} s, "
              f"CPU {', '.join(f'{t:.2f}' for t in cpu)} s; with lines + triaxial + gyro: wall {t_all:.2f} s, "
              f"CPU {c_all:.2f} s (load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)", flush=True)
        result["bench_cpu_s"] = cpu
        result["bench_time_s"] = ts
        result["bench_time_all_s"] = t_all

    summaries, raw = [], {}
    clean = [one(i, None, None, args) for i in range(args.seeds)]
    raw["none"] = clean
    summaries.append(summarise("none", clean))
    print(f"none done: {summaries[-1]}", file=sys.stderr, flush=True)
    for c in causes:
        k = EFFECTS.index(c) + 1
        g = [one(1000 * k + i, c, None, args) for i in range(args.seeds)]
        raw[c] = g
        summaries.append(summarise(c, g))
        print(f"{c} done: {summaries[-1]}", file=sys.stderr, flush=True)
    print(f"\nCurrent diagnosis on the test bench: {args.seeds} seeds per row, {args.duration:g} s at "
          f"{args.fs:g} Hz, {args.speed:g} km/h, {args.pressure:g} bar (sizes drawn at s in [0.5, 1])\n")
    print(table(summaries))
    result["table"] = summaries

    scales = [float(s) for s in args.scales.split(",") if s]
    if scales:
        curve = []
        for c in causes:
            k = EFFECTS.index(c) + 1
            for s in scales:
                g = [one(1000 * k + 500 + i, c, s, args) for i in range(args.curve_seeds)]
                row = summarise(c, g)
                row["scale"] = s
                row["median_size"] = float(np.median([x["named"][0]["size"] for x in g]))
                row["size_unit"] = g[0]["named"][0]["size_unit"]
                curve.append(row)
                print(f"{c} s={s} done", file=sys.stderr, flush=True)
        print(f"\nDetection and gain against effect size ({args.curve_seeds} seeds per point)\n")
        print("| cause | scale s | median size | hit rate | false narrow | median freq. error [%] | median gain [dB] |")
        print("|---|---|---|---|---|---|---|")
        for r in curve:
            print(f"| {r['cause']} | {r['scale']:g} | {r['median_size']:.3g} {r['size_unit']} | {r['hit_rate']:.0%} | "
                  f"{r['false_narrow_runs']}/{r['n']} | {fmt(r['median_frequency_error_pct'], '.1f')} | "
                  f"{fmt(r['median_gain_db'], '.2f')} |")
        result["curve"] = curve
    if args.json:
        from freqscoot.files import write_text

        result["runs"] = raw
        write_text(args.json, json.dumps(result, indent=1, default=str))


if __name__ == "__main__":
    main()
