"""Benchmark of reading real ride recordings (issue #9): read + check + resample of a phone record.

    python benchmarks/bench_measured.py [--minutes 30] [--fs 500]

A 30-minute, 3-axis × 2-location, 500 Hz phone record (the layout of a phone logger:
two preamble lines, semicolon-separated, ns clock with 1 % jitter, trailing separator,
gravity on tilted mounts, two NaN bursts and a 2 s pause) is written to a temporary
directory, then read by :func:`freqscoot.measured.read_run` in a fresh process (one core,
BLAS threads pinned to 1). Printed: wall time of the read (best of 3), peak resident
memory of the read above the process's baseline after imports, and both against the
issue's targets (≤ 5 s; ≤ 10 × the data's size, the data being the 7 numeric columns in
float64).
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

CHILD = r"""
import os, resource, sys, time
for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[v] = "1"
from freqscoot.measured import read_run
import pandas, scipy.interpolate, scipy.signal  # imported before the baseline
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t = time.perf_counter()
run = read_run(sys.argv[1], sys.argv[2])
dt = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(dt, (peak - base) * 1024, run.n_samples, len(run.segment_ranges), run.sample_rate_hz)
"""


def write_record(directory: Path, minutes: float, fs: float) -> tuple[Path, Path, int]:
    import pandas as pd
    import tomli_w

    rng = np.random.default_rng(0)
    n = int(minutes * 60 * fs)
    t = (np.arange(n) + 0.01 * rng.standard_normal(n)) / fs
    keep = (t < 600.0) | (t > 602.0)
    t = t[keep]
    n = t.size
    cols = {"TimestampAcc [ns]": 3544556172608021 + np.round(t * 1e9).astype(np.int64)}
    for loc, tilt in (("Deck", 15.0), ("Bar", 25.0)):
        a = np.radians(tilt)
        v = rng.standard_normal(n)
        cols[f"{loc}X [m/s^2]"] = 0.3 * rng.standard_normal(n)
        cols[f"{loc}Y [m/s^2]"] = (9.80665 + v) * np.sin(a) + 0.3 * rng.standard_normal(n)
        cols[f"{loc}Z [m/s^2]"] = (9.80665 + v) * np.cos(a)
    frame = pd.DataFrame(cols)
    for c in ("DeckX [m/s^2]", "BarZ [m/s^2]"):
        i = int(rng.integers(n // 4, 3 * n // 4))
        frame.loc[i:i + 50, c] = np.nan
    frame[""] = ""          # the trailing separator
    path = directory / "ride_Acc.csv"
    with path.open("w", encoding="utf-8") as fh:
        fh.write("Sensor: benchmark accelerometer\nVendor: freqscoot\n")
        frame.to_csv(fh, sep=";", index=False, float_format="%.4f", na_rep="NaN", lineterminator="\n")
    meta = directory / "ride.toml"
    meta.write_text(tomli_w.dumps({
        "speed_kmh": 20.0, "tire_pressure_bar": 2.5, "rider_mass_kg": 80.0, "time_column": "TimestampAcc [ns]",
        "channels": {"DeckX": "deck", "DeckY": "deck", "DeckZ": "deck", "BarX": "handlebar", "BarY": "handlebar",
                     "BarZ": "handlebar"}}))
    return path, meta, n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--fs", type=float, default=500.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        path, meta, n = write_record(Path(d), args.minutes, args.fs)
        data_bytes = n * 7 * 8
        runs = []
        for _ in range(3):
            out = subprocess.run([sys.executable, "-c", CHILD, str(path), str(meta)], check=True,
                                 capture_output=True, text=True).stdout.split()
            runs.append(out)
        wall = min(float(r[0]) for r in runs)
        mem = max(float(r[1]) for r in runs)
        print("| record | file [MB] | data [MB] | read+check+resample, best of 3 [s] | peak memory [MB] "
              "| memory / data |\n|---|---|---|---|---|---|")
        print(f"| {args.minutes:g} min, 3 axes × 2 locations, {args.fs:g} Hz, jittered ns clock, 2 NaN bursts, "
              f"a 2 s pause | {path.stat().st_size / 1e6:.0f} | {data_bytes / 1e6:.1f} | {wall:.2f} | {mem / 1e6:.0f} "
              f"| {mem / data_bytes:.1f} |")
        print(f"\ntargets: <= 5 s ({'met' if wall <= 5 else 'NOT MET'}), <= 10 x data "
              f"({'met' if mem <= 10 * data_bytes else 'NOT MET'}); {runs[0][2]} samples in {runs[0][3]} segment(s) "
              f"at {float(runs[0][4]):.6g} Hz")


if __name__ == "__main__":
    main()
