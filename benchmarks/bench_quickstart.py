"""The README's Quick start, timed: a fresh-venv install, then ``freqscoot report``.

    python benchmarks/bench_quickstart.py [--repeat N] [--extras notebooks,dask,tdms,explore]

Each repeat makes a new virtual environment in a temporary directory, runs
``pip install .`` (with ``--extras``: ``pip install '.[EXTRAS]'``) from this checkout, then
``freqscoot report`` into the temporary directory; prints wall times, the CPU count and
the load average before and after (the figures depend on the machine and on what else
runs on it). pip's cache is used as a user's would be: a first install on a machine,
downloading every wheel, takes longer.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def timed(cmd, **kw) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, **kw)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--extras", default="", help="comma-separated extras to install too")
    args = ap.parse_args()
    target = f"{ROOT}[{args.extras}]" if args.extras else str(ROOT)
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    load0 = os.getloadavg()[0]
    rows = []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory(prefix="freqscoot-quickstart-") as tmp:
            venv = Path(tmp) / "venv"
            t_venv = timed([sys.executable, "-m", "venv", str(venv)])
            t_pip = timed([str(venv / "bin" / "pip"), "install", "-q", target], env=env)
            t_rep = timed([str(venv / "bin" / "freqscoot"), "report", "--out", str(Path(tmp) / "r.pdf")],
                          env=env, cwd=tmp)
            rows.append((t_venv + t_pip, t_rep))
    print(f"{os.cpu_count()} CPUs, load average {load0:.1f} before, {os.getloadavg()[0]:.1f} after")
    print("| install (venv + pip install" + (f" '.[{args.extras}]'" if args.extras else " .") + ") | freqscoot report |")
    print("|---|---|")
    for a, b in rows:
        print(f"| {a:.0f} s | {b:.0f} s |")


if __name__ == "__main__":
    main()
