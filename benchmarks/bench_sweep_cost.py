"""What one sweep configuration costs in memory and on disk: the constants of freqscoot.sweeps.run
(``RESULT_BYTES``, ``CHUNK_BYTES``, ``PARTS_BYTES``, ``OUTPUT_BYTES``) that ``freqscoot sweep`` checks a
sweep against before any work (docs/sweeps.md).

    python benchmarks/bench_sweep_cost.py [--small 4096] [--large 65536] [--psd-large 32768] [--chunks 1024 8192]

Each measurement is a fresh Python process (so one's high-water mark does not hide the next's): the
paper case swept over ``speed_kmh=10:25:N/16 × frame.mass_kg=-12:12:16`` (half the masses invalid, reasons
of 32 characters, as a real sweep across a bound has), chunks of 1024. Result memory: the slope of the
peak resident set (``VmHWM``, Linux) between the small and the large sweep into ``.nc`` (which holds the
result; both at least one chunk of 1024, so that the chunk's own memory cancels); chunk memory: the
slope of the peak of one chunk's evaluation between the two ``--chunks``; disk: the ``.npz`` of the
first of those chunks and the small sweep's output file, per configuration.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402

CASE = "paper-2.5bar-23kmh"
MASSES = "frame.mass_kg=-12:12:16"
#: Chunk size of the measured sweeps (the constants' own).
SWEEP_CHUNK = 1024

_SWEEP = r"""
import io, json, os, sys
import numpy as np
from pathlib import Path
from freqscoot.sweeps.space import sweep_spec
from freqscoot.sweeps.run import evaluate_chunk, evaluate_points, run_sweep
kind, n, psd, suffix, chunk, folder = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1", sys.argv[4], int(sys.argv[5]), sys.argv[6]
spec = sweep_spec(%(case)r, [f"speed_kmh=10:25:{n // 16}", %(masses)r], psd=psd, chunk_size=chunk)
out = {}
if kind == "chunk":
    evaluate_points(spec.base_config, spec.points(0, 16), psd=psd)   # warm-up: imports and caches
    a = evaluate_chunk(spec, 0)
    buf = io.BytesIO(); np.savez(buf, **a)
    out["parts_bytes"] = len(buf.getvalue()) / chunk
else:
    path = Path(folder) / f"sweep{suffix}"
    run_sweep(spec, path, progress=False, load=False)
    out["file_bytes"] = path.stat().st_size / spec.size
    path.unlink()
# The process's own peak, VmHWM of /proc/self/status (the address space's high-water mark, new at
# exec). Not ru_maxrss: Linux folds the pre-exec address space's peak into it, i.e. the parent's
# resident size at the fork, so a parent larger than a chunk's peak (a test process that has
# imported xarray and the sweeps, ~180 MB) set the smaller chunk's figure and the slope came out
# at a third of the constant's.
with open("/proc/self/status") as fh:
    out["peak_bytes"] = next(int(line.split()[1]) for line in fh if line.startswith("VmHWM:")) * 1024   # kB
print(json.dumps(out))
""" % {"case": CASE, "masses": MASSES}


def measure(kind: str, n: int, psd: bool, suffix: str = ".nc", chunk: int = SWEEP_CHUNK) -> dict:
    """``{"peak_bytes", "file_bytes" | "parts_bytes"}`` of one sweep (``kind="sweep"``) or one chunk
    (``kind="chunk"``, ``n = chunk``) in a fresh process."""
    with tempfile.TemporaryDirectory() as folder:
        proc = subprocess.run([sys.executable, "-c", _SWEEP, kind, str(n), "1" if psd else "0", suffix, str(chunk),
                               folder], capture_output=True, text=True, check=True,
                              env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    return json.loads(proc.stdout.strip().splitlines()[-1])


def costs(small: int, large: int, psd_large: int, chunks: tuple[int, int] = (1024, 8192)) -> list[dict]:
    """The measured cost of a configuration beside the constant of freqscoot.sweeps.run, one dict
    ``{"constant", "psd", "measured", "used"}`` [B per configuration] per row of the table."""
    from freqscoot.sweeps import run

    rows = []
    for psd in (False, True):
        top = psd_large if psd else large
        a, b = measure("sweep", small, psd), measure("sweep", top, psd)
        c1, c2 = (measure("chunk", c, psd, chunk=c) for c in chunks)
        for name, got, used in (
                ("RESULT_BYTES", (b["peak_bytes"] - a["peak_bytes"]) / (top - small), run.RESULT_BYTES[psd]),
                ("CHUNK_BYTES", (c2["peak_bytes"] - c1["peak_bytes"]) / (chunks[1] - chunks[0]), run.CHUNK_BYTES[psd]),
                ("PARTS_BYTES", c1["parts_bytes"], run.PARTS_BYTES[psd]),
                ("OUTPUT_BYTES .nc", a["file_bytes"], run.OUTPUT_BYTES[(".nc", psd)])):
            rows.append({"constant": name, "psd": psd, "measured": got, "used": used})
    csv = measure("sweep", small, False, ".csv")["file_bytes"]
    rows.append({"constant": "OUTPUT_BYTES .csv", "psd": False, "measured": csv, "used": run.OUTPUT_BYTES[(".csv", False)]})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--small", type=int, default=4096)
    ap.add_argument("--large", type=int, default=65536)
    ap.add_argument("--psd-large", type=int, default=32768)
    ap.add_argument("--chunks", type=int, nargs=2, default=(1024, 8192), metavar=("C1", "C2"))
    args = ap.parse_args(argv)
    if args.small < SWEEP_CHUNK:
        ap.error(f"--small {args.small}: must be >= {SWEEP_CHUNK}, the sweeps' chunk (below it the result's slope "
                 "also counts the chunk growing)")
    if not args.small < min(args.large, args.psd_large):
        ap.error(f"--large {args.large} and --psd-large {args.psd_large} must be > --small {args.small}")
    if not 0 < args.chunks[0] < args.chunks[1]:
        ap.error(f"--chunks {args.chunks[0]} {args.chunks[1]}: must be 0 < C1 < C2")
    print("| constant | psd | measured [B/configuration] | in freqscoot.sweeps.run |")
    print("|---|---|---|---|")
    for r in costs(args.small, args.large, args.psd_large, tuple(args.chunks)):
        print(f"| {r['constant']} | {r['psd']} | {r['measured']:.0f} | {r['used']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
