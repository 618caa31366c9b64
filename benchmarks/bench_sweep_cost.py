"""What one sweep configuration costs in memory and on disk: the constants of freqscoot.sweeps.run
(``RESULT_BYTES``, ``CHUNK_BYTES``, ``PARTS_BYTES``, ``OUTPUT_BYTES``) that ``freqscoot sweep`` checks a
sweep against before any work (docs/sweeps.md).

    python benchmarks/bench_sweep_cost.py [--small 4096] [--large 65536] [--psd-large 32768]

Each measurement is a fresh Python process (so one's high-water mark does not hide the next's): the
paper case swept over ``speed_kmh=10:25:N/16 × frame.mass_kg=-12:12:16`` (half the masses invalid, reasons
of 32 characters, as a real sweep across a bound has), chunks of 1024. Result memory: the slope of the
peak resident set (``ru_maxrss``) between the small and the large sweep into ``.nc`` (which holds the
result); chunk memory: the slope of the peak of one chunk's evaluation between chunks of 1024 and 8192;
disk: the ``.npz`` of a chunk and the output file, per configuration.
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

_SWEEP = r"""
import io, json, os, resource, sys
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
out["peak_bytes"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024   # Linux: kB
print(json.dumps(out))
""" % {"case": CASE, "masses": MASSES}


def measure(kind: str, n: int, psd: bool, suffix: str = ".nc", chunk: int = 1024) -> dict:
    """``{"peak_bytes", "file_bytes" | "parts_bytes"}`` of one sweep (``kind="sweep"``) or one chunk
    (``kind="chunk"``, ``n = chunk``) in a fresh process."""
    with tempfile.TemporaryDirectory() as folder:
        proc = subprocess.run([sys.executable, "-c", _SWEEP, kind, str(n), "1" if psd else "0", suffix, str(chunk),
                               folder], capture_output=True, text=True, check=True,
                              env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    return json.loads(proc.stdout.strip().splitlines()[-1])


def result_bytes(psd: bool, small: int, large: int) -> float:
    """Memory of the held (.nc) result per configuration [B]: slope of the peak between two sizes."""
    a, b = measure("sweep", small, psd), measure("sweep", large, psd)
    return (b["peak_bytes"] - a["peak_bytes"]) / (large - small)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--small", type=int, default=4096)
    ap.add_argument("--large", type=int, default=65536)
    ap.add_argument("--psd-large", type=int, default=32768)
    args = ap.parse_args(argv)
    from freqscoot.sweeps import run

    rows = []
    for psd in (False, True):
        large = args.psd_large if psd else args.large
        res = result_bytes(psd, args.small, large)
        c1, c8 = measure("chunk", 1024, psd, chunk=1024), measure("chunk", 8192, psd, chunk=8192)
        chunk = (c8["peak_bytes"] - c1["peak_bytes"]) / (8192 - 1024)
        nc = measure("sweep", args.small, psd, ".nc")["file_bytes"]
        rows.append(("RESULT_BYTES", psd, res, run.RESULT_BYTES[psd]))
        rows.append(("CHUNK_BYTES", psd, chunk, run.CHUNK_BYTES[psd]))
        rows.append(("PARTS_BYTES", psd, c1["parts_bytes"], run.PARTS_BYTES[psd]))
        rows.append(("OUTPUT_BYTES .nc", psd, nc, run.OUTPUT_BYTES[(".nc", psd)]))
    csv = measure("sweep", args.small, False, ".csv")["file_bytes"]
    rows.append(("OUTPUT_BYTES .csv", False, csv, run.OUTPUT_BYTES[(".csv", False)]))
    print("| constant | psd | measured [B/configuration] | in freqscoot.sweeps.run |")
    print("|---|---|---|---|")
    for name, psd, got, used in rows:
        print(f"| {name} | {psd} | {got:.0f} | {used} |")


if __name__ == "__main__":
    main()
