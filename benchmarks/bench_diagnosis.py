"""Benchmark of the diagnosis (issues #4, #8): time of one diagnosis and the detection tables.

    python benchmarks/bench_diagnosis.py [--seeds N] [--clean-seeds M] [--skip-table] [--sizes]

1. Diagnosis time (CPU seconds of this process, BLAS threads pinned to 1, best of 3) of a
   120 s, four-channel, 2 kHz run: test-bench runs (:mod:`freqscoot.testbench`: no named
   effect, wheel lines, an unmodelled mode, a road cut-off, a quiet run) and the project's
   own hidden-effect run (an unmodelled mode); :data:`TIMED_RUNS`.
2. The detection table on the test bench: per named effect N seeds, plus M seeds with no
   named effect (60 s at 1 kHz): hit rate, runs with a false narrow finding, median
   frequency error, median gain (on the band the issue judges), gain criterion, median time;
   and how many of the findings are split-robust (the named effects' own, and the others).
3. The same table on the project's own model (:mod:`freqscoot.diagnosis.generator`).
4. ``--sizes``: detection and gain against effect size on the bench (size scale s = 0.1…1).
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

from freqscoot.errors import FreqscootError  # noqa: E402
from freqscoot.diagnosis import diagnose  # noqa: E402
from freqscoot.diagnosis.generator import hidden_effect_run  # noqa: E402
from freqscoot.diagnosis.scoring import (BENCH_CONDITIONS, QUIET, markdown_summary, own_model_rows,  # noqa: E402
                                        run_bench, summary_rows)
from freqscoot.testbench import bench_run  # noqa: E402

#: Named effects of the bench that the diagnosis has a cause for.
BENCH_EFFECTS = ("periodic_excitation", "sensor_noise", "speed_mismatch", "unmodelled_mode", "rider_input",
                 "orientation_leak", "road_cutoff")
OWN_EFFECTS = ("sensor_noise", "road_cutoff", "periodic_excitation", "unmodelled_mode", "stiffness_mismatch",
               "damping_mismatch", "speed_mismatch", "road_waviness", "tire_enveloping")


def _cpu(fn, repeat=3):
    best = None
    for _ in range(repeat):
        t = time.process_time()
        out = fn()
        dt = time.process_time() - t
        best = dt if best is None else min(best, dt)
    return best, out


#: The timed runs (120 s, four channels, 2 kHz): name -> a function making (run, config, axes).
TIMED_RUNS = {
    "test bench, no named effect": lambda: _bench(3, ()),
    "test bench, wheel lines": lambda: _bench(4, ("periodic_excitation",)),
    "own model, unmodelled mode": lambda: (lambda s: (s.run, s.config, None))(
        hidden_effect_run(1, "unmodelled_mode", duration_s=120.0, fs=2000.0)),
    "test bench, unmodelled mode": lambda: _bench(4, ("unmodelled_mode",)),
    "test bench, road cut-off": lambda: _bench(4, ("road_cutoff",)),
    "test bench, no named effect, quiet run": lambda: _bench(3, (), **QUIET),
}


def _bench(seed, effects, **conditions):
    b = bench_run(seed, effects, duration_s=120.0, fs=2000.0, **conditions)
    return b.run, None, b.axes


def timing():
    print("| run (120 s, 4 channels, 2 kHz) | findings | diagnosis CPU time, best of 3 [s] |\n|---|---|---|")
    for name, make in TIMED_RUNS.items():
        run, cfg, axes = make()
        t, d = _cpu(lambda: diagnose(run, cfg, axes=axes))
        print(f"| {name} | {', '.join(d.causes) or '–'} | {t:.2f} |", flush=True)
    print()


def _tally_split(robust: dict, res: dict, named: str | None) -> None:
    """Add ``res``'s findings to ``robust`` {kind: [split-robust, all]}: the named effect's own finding,
    or any other finding (``acceptance.split_robustness``)."""
    for f in res["findings"]:
        m = robust.setdefault("named effect" if f["cause"] == named else "other findings", [0, 0])
        m[0] += f["evidence"].get("split_robust") is True
        m[1] += 1


def bench_table(seeds, clean_seeds, robust: dict | None = None):
    """One row per bench effect (under its riding condition, ``scoring.BENCH_CONDITIONS``),
    and the runs without one under each condition used. ``robust`` (a dict) collects how many
    findings are split-robust (:func:`_tally_split`)."""
    robust = {} if robust is None else robust
    table = []
    for cause in BENCH_EFFECTS:
        graded, times = [], []
        for s in seeds:
            g, res, t = run_bench(s, (cause,), **BENCH_CONDITIONS.get(cause, {}))
            _tally_split(robust, res, cause)
            graded.append(g)
            times.append(t)
        row = summary_rows(cause, graded, times)
        if cause in BENCH_CONDITIONS:
            row["cause"] += " (quiet run)"
        table.append(row)
    for label, cond in (("none", {}), ("none (quiet run)", QUIET)):
        graded, times = [], []
        for s in clean_seeds:
            g, res, t = run_bench(s, (), **cond)
            _tally_split(robust, res, None)
            graded.append(g)
            times.append(t)
        row = summary_rows("none", graded, times)
        row["cause"] = label
        table.append(row)
    return table


def size_table(seeds, scales=(0.1, 0.25, 0.5, 0.75, 1.0), causes=BENCH_EFFECTS):
    """Detection and gain against effect size; a seed whose bench simulation fails (the
    nonlinear tire iteration not converging under large rider pushes) is counted apart."""
    print("| cause | size scale s | hit rate | median gain [dB] | gain criterion met | simulation failed |\n"
          "|---|---|---|---|---|---|")
    for cause in causes:
        for s_ in scales:
            rows, failed = [], 0
            for s in seeds:
                try:
                    rows.append(run_bench(s, (cause,), sizes=s_, **BENCH_CONDITIONS.get(cause, {}))[0]["named"][0])
                except FreqscootError:
                    failed += 1
            gains = sorted(r["judged_gain_db"] for r in rows if r["judged_gain_db"] is not None)
            med = gains[len(gains) // 2] if gains else None
            print(f"| {cause} | {s_:g} | {sum(r['hit'] for r in rows)}/{len(rows)} | "
                  f"{'–' if med is None else format(med, '.2f')} | {sum(r['criterion_met'] for r in rows)}/{len(rows)} "
                  f"| {failed} |", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--clean-seeds", type=int, default=20)
    ap.add_argument("--skip-table", action="store_true")
    ap.add_argument("--skip-own", action="store_true")
    ap.add_argument("--skip-bench", action="store_true", help="the own-model table only")
    ap.add_argument("--skip-timing", action="store_true")
    ap.add_argument("--sizes", action="store_true")
    ap.add_argument("--causes", nargs="+", default=list(BENCH_EFFECTS), choices=list(BENCH_EFFECTS),
                    help="bench effects of the --sizes curves")
    args = ap.parse_args()
    if not args.skip_timing:
        timing()
    if not args.skip_table:
        if not args.skip_bench:
            t = time.perf_counter()
            print("Test bench (60 s, 1 kHz):\n")
            robust = {}
            print(markdown_summary(bench_table(range(args.seeds), range(100, 100 + args.clean_seeds), robust)))
            print(f"\n({args.seeds} seeds per effect, {args.clean_seeds} without; {time.perf_counter() - t:.0f} s)\n")
            print("Split-robust findings (their held-out check also passes at a 40 % and a 60 % split): "
                  + ", ".join(f"{k} {a}/{n}" for k, (a, n) in sorted(robust.items())) + "\n")
        if not args.skip_own:
            t = time.perf_counter()
            print("Own model (hidden-effect generator, 60 s, 1 kHz):\n")
            print(markdown_summary(own_model_rows(OWN_EFFECTS, range(args.seeds))))
            print(f"\n({args.seeds} seeds per cause; {time.perf_counter() - t:.0f} s)\n")
    if args.sizes:
        size_table(range(args.seeds), causes=args.causes)


if __name__ == "__main__":
    main()
