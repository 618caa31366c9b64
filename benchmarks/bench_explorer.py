"""Benchmark of the explorer (issue #10: one update ≤ 150 ms on one core, model and redraw).

Run:  python benchmarks/bench_explorer.py            (prints a Markdown table, writes nothing)
      python benchmarks/bench_explorer.py --json

One update is what a slider release does: :meth:`Explorer.update` — build and validate the
design, :func:`freqscoot.explorer.snapshot` (one batched metrics+PSD evaluation, the mode
list), replace curves and marks, blit and PNG-encode the figure, fill the tables. The moves
walk every control of the case over its range (speed, pressure, rider mass, road class,
λ_min and, for the design case, the 12 suspension/isolation parameters), so the y-range
changes that force a full render are counted as they come. Wall time and process CPU time
are both printed: on a shared machine the CPU time is the better estimate of one free core.
Single-threaded BLAS (the target is "on one core").
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import freqscoot as fs  # noqa: E402
from freqscoot.explorer import snapshot  # noqa: E402

CASES = ("paper-2.5bar-23kmh", "design-suspension-isolation")
TARGET_MS = 150.0


def moves(app, per_control: int):
    """Slider values to visit: ``per_control`` points across each control's range, then back."""
    out = []
    for path, c in app.controls.items():
        if c.kind == "choice":
            vals = list(c.options)
        elif c.kind == "log":
            vals = list(np.geomspace(c.lo, c.hi, per_control))
        else:
            vals = list(np.linspace(c.lo, c.hi, per_control))
        out += [(path, v) for v in vals] + [(path, c.value)]
    return out


def bench_case(case: str, per_control: int) -> dict:
    app = fs.explore(case)
    wall, cpu, model = [], [], []
    for path, v in moves(app, 3):                     # warm-up: caches, first full renders
        app.set(**{path: v})
    renders0 = app.figure.full_renders
    for path, v in moves(app, per_control):
        t0, c0 = time.perf_counter(), time.process_time()
        app.set(**{path: v})
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        t0 = time.perf_counter()
        snapshot(app.config)
        model.append(time.perf_counter() - t0)
    wall, cpu, model = (1e3 * np.array(x) for x in (wall, cpu, model))
    return {"case": case, "updates": int(wall.size), "full_renders": app.figure.full_renders - renders0,
            "wall_ms": {q: float(np.percentile(wall, p)) for q, p in (("median", 50), ("p90", 90), ("max", 100))},
            "cpu_ms": {q: float(np.percentile(cpu, p)) for q, p in (("median", 50), ("p90", 90), ("max", 100))},
            "model_wall_ms_median": float(np.median(model)),
            "within_target": float(np.mean(cpu <= TARGET_MS))}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--per-control", type=int, default=9, help="values visited across each control's range")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = [bench_case(c, args.per_control) for c in CASES]
    load = os.getloadavg()[0]
    if args.json:
        print(json.dumps({"cases": res, "load_average_1min": load}, indent=2))
        return
    print(f"One explorer update (slider release → model, figure, tables), {os.cpu_count()} CPUs, "
          f"load average {load:.1f}; target {TARGET_MS:g} ms on one core\n")
    print("| case | updates | CPU median / p90 / max | wall median / p90 / max | model alone (wall, median) "
          "| full renders | CPU ≤ target |")
    print("|---|---|---|---|---|---|---|")
    for r in res:
        c, w = r["cpu_ms"], r["wall_ms"]
        print(f"| {r['case']} | {r['updates']} | {c['median']:.0f} / {c['p90']:.0f} / {c['max']:.0f} ms | "
              f"{w['median']:.0f} / {w['p90']:.0f} / {w['max']:.0f} ms | {r['model_wall_ms_median']:.0f} ms | "
              f"{r['full_renders']} | {100 * r['within_target']:.0f} % |")


if __name__ == "__main__":
    main()
