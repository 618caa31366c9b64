"""False alarms under riding conditions the test tables do not fix (issue #8: "at most one run
with any narrow finding" over clean runs).

    python benchmarks/bench_false_alarms.py [--seeds 20] [--first-seed 200] [--conditions NAME,...] [--json OUT]

Clean test-bench runs (:func:`freqscoot.testbench.bench_run`, no named effect: every difference
from the model is a calibration difference or background) under each condition of
:data:`CONDITIONS`, diagnosed as the tests do (``intervals=False``) and graded by
:func:`freqscoot.diagnosis.scoring.grade_bench`. Prints per condition the runs, the runs with a
narrow finding (``periodic_excitation``, ``unmodelled_mode``, ``speed_mismatch``, ``sensor_noise``
where the floor is not the sensors') and which, and the binomial probability of at least that many
at the design rate of 1 % per run (:mod:`freqscoot.diagnosis.significance`). The test tables use
seeds 100-119 at 23 km/h and 6 km/h; the default seeds here, 200-219, are others.
A run the bench refuses (its nonlinear tire diverging on a rough road) is counted as refused.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

#: name -> (bench_run keywords, channels kept or None for all four, what it stands for).
CONDITIONS = {
    "23kmh": ({}, None, "the tables' condition (2.5 bar, class A/B, 60 s at 1 kHz)"),
    "1.5bar": ({"tire_pressure_bar": 1.5}, None, "soft tires (the paper's second case)"),
    "12kmh": ({"speed_kmh": 12.0}, None, "slow"),
    "18kmh": ({"speed_kmh": 18.0}, None, "between the paper's two speeds"),
    "classC_12kmh": ({"road_class": "C", "speed_kmh": 12.0}, None, "a rough road, slow (class C at 23 km/h "
                                                                       "diverges the bench's nonlinear tire)"),
    "120s_2kHz": ({"duration_s": 120.0, "fs": 2000.0}, None, "the issue's record"),
    "30s": ({"duration_s": 30.0}, None, "a short record"),
    "triaxial_gyro": ({"triaxial": True, "gyro": True}, None, "triaxial sensors projected on gravity, with gyros"),
    "handlebar": ({}, ("handlebar",), "one sensor on the handlebar"),
    "phone_200Hz": ({"fs": 200.0, "triaxial": True, "gyro": True}, ("handlebar",),
                    "a phone on the handlebar: 200 Hz, triaxial, gyro"),
    "deck_handlebar": ({}, ("deck", "handlebar"), "no hub sensors"),
}
#: The design rate of a narrow false alarm per run (freqscoot.diagnosis.significance).
DESIGN_RATE = 0.01


def keep_channels(bench, names):
    """``(run, axes)`` of a :class:`~freqscoot.testbench.BenchRun` with only the channels ``names``
    (and their axes), or all where ``names`` is None."""
    if names is None:
        return bench.run, bench.axes
    run = dataclasses.replace(bench.run, channels={k: v for k, v in bench.run.channels.items() if k in names})
    axes = {k: v for k, v in (bench.axes or {}).items() if k.split("_")[0] in names} or None
    return run, axes


def run_condition(name: str, seeds) -> dict:
    """Diagnose the clean runs of one condition: counts, the narrow findings per run, CPU seconds."""
    from freqscoot.diagnosis.diagnose import diagnose
    from freqscoot.diagnosis.scoring import grade_bench
    from freqscoot.errors import FreqscootError
    from freqscoot.testbench import bench_run

    kw, names, _ = CONDITIONS[name]
    rows, refused = [], []
    for seed in seeds:
        conditions = {"duration_s": 60.0, "fs": 1000.0, **kw}
        try:
            b = bench_run(seed, (), None, **conditions)
        except FreqscootError as e:
            refused.append((seed, str(e)))
            continue
        run, axes = keep_channels(b, names)
        t = time.process_time()
        res = diagnose(run, None, axes=axes, intervals=False).to_dict()
        cpu = time.process_time() - t
        narrow = grade_bench(b, res)["narrow_findings"]
        details = [{"cause": f["cause"], "frequency_hz": f["frequency_hz"], "channels": f["channels"]}
                   for f in res["findings"] if f["cause"] in narrow]
        rows.append({"seed": seed, "narrow": narrow, "details": details, "cpu_s": cpu})
    return {"condition": name, "rows": rows, "refused": refused}


def tail_probability(k: int, n: int, p: float = DESIGN_RATE) -> float:
    """P(X ≥ k) for X ~ Binomial(n, p)."""
    from scipy.stats import binom

    return float(binom.sf(k - 1, n, p)) if k > 0 else 1.0


def markdown(results) -> str:
    out = ["| condition | runs | with a narrow finding | P(≥ that many at 1 %/run) | findings | median CPU [s] |",
           "|---|---|---|---|---|---|"]
    for r in results:
        n, hits = len(r["rows"]), [x for x in r["rows"] if x["narrow"]]
        what = "; ".join(f"seed {x['seed']}: " + ", ".join(
            f"{d['cause']}" + (f" {d['frequency_hz']:.1f} Hz" if d["frequency_hz"] else "") + f" ({'/'.join(d['channels'])})"
            for d in x["details"]) for x in hits) or "–"
        cpu = sorted(x["cpu_s"] for x in r["rows"])
        refused = f" (+{len(r['refused'])} refused)" if r["refused"] else ""
        out.append(f"| {r['condition']} | {n}{refused} | {len(hits)} | {tail_probability(len(hits), n):.3g} | {what} | "
                   f"{cpu[len(cpu) // 2] if cpu else float('nan'):.2f} |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="clean runs per condition (default 20)")
    ap.add_argument("--first-seed", type=int, default=200, help="first seed (default 200)")
    ap.add_argument("--conditions", default=",".join(CONDITIONS),
                    help=f"comma-separated, of {', '.join(CONDITIONS)} (default all)")
    ap.add_argument("--json", help="write the per-run results here")
    args = ap.parse_args(argv)
    names = [c.strip() for c in args.conditions.split(",") if c.strip()]
    unknown = [c for c in names if c not in CONDITIONS]
    if unknown:
        print(f"bench_false_alarms: error: conditions = {unknown[0]!r}: must be one of {', '.join(CONDITIONS)}",
              file=sys.stderr)
        return 2
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    results = []
    for c in names:
        print(f"{c}: {CONDITIONS[c][2]} ...", file=sys.stderr, flush=True)
        results.append(run_condition(c, seeds))
    print(f"Clean test-bench runs, seeds {seeds.start}-{seeds.stop - 1} (no named effect):\n")
    print(markdown(results))
    if args.json:
        from freqscoot.files import write_text

        write_text(args.json, json.dumps(results, indent=1), field="--json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
