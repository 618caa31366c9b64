"""Benchmark of the identification (issue #8, item 4): fit time and interval coverage.

    python benchmarks/bench_identification.py [--repeats 3] [--coverage N] [--duration S] [--bench N]

1. Fit time of ``identify`` (estimates, profile intervals, identifiability) on a 120 s,
   four-channel, 2 kHz reference run, for 2, 3 and 4 free parameters, on one core (BLAS
   threads pinned to 1): best of ``--repeats``, with the model evaluations and batched calls.
2. ``--coverage N``: over N seeds of reference runs (``--duration`` s, 2 kHz) of the
   2.5 bar case with front tire damping 80 instead of 100 N·s/m, speed 21 instead of
   23 km/h and rider mass 70 instead of 80 kg (the sidecar says the case's values), the
   share of seeds whose 95 % interval holds the truth, per parameter, on a Gaussian road
   and on the reference's own deterministic-amplitude road; also the median residual
   correlation length c_e before its floor at c.
3. ``--bench N``: the same on N test-bench runs (:mod:`freqscoot.testbench`, a
   structurally different scooter, no named effect) for the parameters both models share
   (front and rear tire damping, rider mass, speed).
Printed as Markdown.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from freqscoot.identification import identify, run_spectra, synthetic  # noqa: E402
from freqscoot.identification.intervals import MAX_LAG_BINS  # noqa: E402

CASE = "paper-2.5bar-23kmh"
TRUTH = {"tires.damping_front_Ns_m": 80.0, "speed_kmh": 21.0, "rider_mass_kg": 70.0}
FREE_SETS = {2: ["tires.damping_front_Ns_m", "speed_kmh"],
             3: ["tires.damping_front_Ns_m", "speed_kmh", "rider_mass_kg"],
             4: ["tires.damping_front_Ns_m", "tires.damping_rear_Ns_m", "speed_kmh", "rider_mass_kg"]}


def raw_correlation_length(res, run):
    """c_e without its floor at c (to show how a right model's residuals correlate)."""
    from freqscoot.identification.likelihood import SpectralModel

    data = run_spectra(run).below(res.band_hz[1] + 1e-9)
    m = SpectralModel(data, res.config, [])
    B, _ = m.unit_psd(np.zeros((1, 0)))
    S = res.gd_n0 * B[0]
    r = np.sqrt(data.weight) * (data.psd / S - 1.0)
    r = r - r.mean(axis=1, keepdims=True)
    L = min(MAX_LAG_BINS, r.shape[1] // 4)
    rho = np.array([np.sum(r[:, k:] * r[:, :-k]) for k in range(1, L + 1)]) / np.sum(r * r)
    return 1.0 + 2.0 * np.sum((1.0 - np.arange(1, L + 1) / (L + 1)) * rho)


def timing(repeats):
    run = synthetic.reference_run(CASE, TRUTH, 1, 120.0, 2000.0)
    print("| free parameters | fit time, best of %d [s] | model evaluations | batched calls | "
          "error before → after [dB] |\n|---|---|---|---|---|" % repeats)
    for n, free in FREE_SETS.items():
        best = np.inf
        for _ in range(repeats):
            t = time.perf_counter()
            res = identify(run, CASE, free)
            best = min(best, time.perf_counter() - t)
        print(f"| {n}: {', '.join(free)} | {best:.2f} | {res.evaluations} | {res.batched_calls} | "
              f"{res.error_db_before:.2f} → {res.error_db_after:.2f} |")
    print("\n(120 s, 4 channels, 2 kHz reference run, Gaussian road; the time includes the Welch spectra)\n")


def coverage(n, duration):
    print(f"| road | seeds | {' | '.join(TRUTH)} | median c_e (raw) | time per seed [s] |\n"
          f"|---|---|{'---|' * len(TRUTH)}---|---|")
    for gaussian in (True, False):
        inside = {k: 0 for k in TRUTH}
        ce = []
        t = time.perf_counter()
        for seed in range(n):
            run = synthetic.reference_run(CASE, TRUTH, seed, duration, 2000.0, gaussian=gaussian)
            res = identify(run, CASE, list(TRUTH))
            for k, v in TRUTH.items():
                p = res.parameters[k]
                inside[k] += bool(p.identifiable and p.interval_95[0] <= v <= p.interval_95[1])
            ce.append(raw_correlation_length(res, run))
        dt = (time.perf_counter() - t) / n
        cells = " | ".join(f"{100 * inside[k] / n:.1f} %" for k in TRUTH)
        print(f"| {'Gaussian (Rayleigh amplitudes)' if gaussian else 'reference (fixed amplitudes)'} | {n} | {cells} | "
              f"{np.median(ce):.2f} | {dt:.2f} |")
    print(f"\n({duration:g} s records at 2 kHz; c = 1.94 for a right model)\n")


def bench(n):
    from freqscoot.testbench import bench_run

    keys = FREE_SETS[4]
    inside = {k: 0 for k in keys}
    rows = []
    for seed in range(n):
        b = bench_run(seed, (), duration_s=120.0, fs=2000.0)
        truth = {c.parameter: c.bench_value for c in b.truth.calibration}
        truth["rider_mass_kg"] = b.truth.operating["rider_mass_kg"]
        truth["speed_kmh"] = b.truth.operating["true_speed_kmh"]
        t = time.perf_counter()
        res = identify(b.run, b.config, keys)
        dt = time.perf_counter() - t
        cells = []
        for k in keys:
            p = res.parameters[k]
            ok = bool(p.identifiable and p.interval_95[0] <= truth[k] <= p.interval_95[1])
            inside[k] += ok
            cells.append(f"{truth[k]:.4g} in [{p.interval_95[0]:.4g}, {p.interval_95[1]:.4g}]" if p.identifiable
                         else f"{truth[k]:.4g}: unidentifiable")
        rows.append(f"| {seed} | {' | '.join(cells)} | {res.error_db_before:.2f} → {res.error_db_after:.2f} | "
                    f"{res.residual_correlation_bins:.1f} | {dt:.1f} |")
    print(f"| seed | {' | '.join(keys)} | error [dB] | c_e [bins] | fit [s] |\n|---|{'---|' * len(keys)}---|---|---|")
    print("\n".join(rows))
    print(f"| **coverage** | {' | '.join(f'{inside[k]}/{n}' for k in keys)} | | | |\n")
    print("(test-bench runs, 120 s at 2 kHz, no named effect; truth: the bench's own values)\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--coverage", type=int, default=0, metavar="N")
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--bench", type=int, default=0, metavar="N")
    ap.add_argument("--skip-timing", action="store_true")
    args = ap.parse_args()
    if not args.skip_timing:
        timing(args.repeats)
    if args.coverage:
        coverage(args.coverage, args.duration)
    if args.bench:
        bench(args.bench)


if __name__ == "__main__":
    main()
