"""Benchmarks of the core (issue: direct PSD speed, time-domain reference, python-control).

Run:  python benchmarks/bench_core.py            (prints a Markdown table, writes nothing)
      python benchmarks/bench_core.py --json     (machine-readable)

Single-threaded BLAS (the targets are "on one core"): the thread-count variables are set
before numpy is imported.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import control  # noqa: E402
import numpy as np  # noqa: E402

import freqscoot as fs  # noqa: E402
from freqscoot.analysis import POINTS  # noqa: E402
from freqscoot.linearity import psd_deviation_db  # noqa: E402
from freqscoot.simulation import simulate  # noqa: E402
from freqscoot.spectra.welch import welch_psd  # noqa: E402

CASE = "paper-2.5bar-23kmh"


def median_time(fn, repeat=51, warmup=3):
    for _ in range(warmup):
        fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def time_vs_direct_db(cfg) -> tuple[dict, float]:
    """Mean absolute dB deviation 1-60 Hz of a time-domain run (120 s at 2 kHz, road seed 1,
    Welch 0.5 Hz) from the direct PSDs, per point, and the run's wall time [s] (simulation + Welch).
    Deterministic (seeded road): docs/performance.md quotes these numbers."""
    t0 = time.perf_counter()
    sim = simulate(cfg, 120.0, 2000.0, seed=1)
    wl = welch_psd(np.stack([sim.outputs[p] for p in POINTS]), 2000.0, resolution_hz=0.5)
    elapsed = time.perf_counter() - t0
    sel = (wl.frequency_hz >= 1) & (wl.frequency_hz <= 60)
    d = fs.psd(cfg, wl.frequency_hz[sel], outputs=POINTS)
    return {p: psd_deviation_db(wl.frequency_hz[sel], wl.psd[i][sel], d[p]) for i, p in enumerate(POINTS)}, elapsed


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    cfg = fs.load_config(CASE)
    f = np.linspace(1.0, 100.0, 2048)
    res = {}

    # 1. Direct PSD, four outputs, 2048 frequencies (config already loaded; assembly included).
    res["direct_psd_ms"] = 1e3 * median_time(lambda: fs.psd(cfg, f, outputs=POINTS))

    # 2. Plain python-control: frequency_response of the MIMO system + the same PSD algebra.
    model = fs.linear_model(cfg)
    sys = fs.state_space(cfg)
    w = 2 * np.pi * f
    tau = float(model.delay_s)
    G = fs.psd(cfg, f, outputs=("deck",)).road_psd
    idx = [list(sys.output_labels).index(p) for p in POINTS]

    def control_psd():
        H = control.frequency_response(sys, w).complex[idx]          # (4, 2, nf) per m/s
        h = (H[:, 0] + H[:, 1] * np.exp(-1j * w * tau)) * (1j * w)
        return np.abs(h) ** 2 * G

    res["control_frequency_response_ms"] = 1e3 * median_time(control_psd, repeat=11)
    ref = control_psd()
    direct = fs.psd(cfg, f, outputs=POINTS)
    pos = ref[0] > 0                                   # above v/λ_min both are exactly 0
    res["direct_vs_control_max_rel_diff"] = float(max(np.max(np.abs(direct[p][pos] / ref[i][pos] - 1))
                                                     for i, p in enumerate(POINTS)))

    # 3. Time-domain reference: 120 s at 2 kHz + Welch (0.5 Hz), and its accuracy.
    res["time_vs_direct_db"], res["time_domain_s"] = time_vs_direct_db(cfg)
    res["speedup_vs_time_domain"] = res["time_domain_s"] / (res["direct_psd_ms"] * 1e-3)
    res["speedup_vs_control"] = res["control_frequency_response_ms"] / res["direct_psd_ms"]
    res["modes_hz"] = {c: {m.character: round(m.frequency_hz, 3) for m in fs.modes(c)} for c in fs.CASES}

    if args.json:
        print(json.dumps(res, indent=2))
        return
    print("| benchmark | value |\n|---|---|")
    print(f"| direct PSD, 4 outputs, 2048 frequencies (median, 1 core) | {res['direct_psd_ms']:.2f} ms |")
    print(f"| same PSDs via `control.frequency_response` (median) | {res['control_frequency_response_ms']:.2f} ms "
          f"({res['speedup_vs_control']:.1f}× slower; max rel. diff {res['direct_vs_control_max_rel_diff']:.1e}) |")
    print(f"| time-domain reference, 120 s at 2 kHz + Welch | {res['time_domain_s']:.2f} s "
          f"({res['speedup_vs_time_domain']:.0f}× slower than direct) |")
    dev = ", ".join(f"{p} {v:.2f}" for p, v in res["time_vs_direct_db"].items())
    print(f"| time-domain vs direct, mean abs dB deviation 1-60 Hz | {dev} dB |")
    for c, m in res["modes_hz"].items():
        print(f"| modes {c} | " + ", ".join(f"{k} {v:.2f} Hz" for k, v in m.items()) + " |")


if __name__ == "__main__":
    main()
